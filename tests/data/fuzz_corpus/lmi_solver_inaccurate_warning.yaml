# fuzz: validate 0 2
# An ellipse 1 mm by 1.5 m (D = 766 rad/s): cvxpy's "UserWarning: Solution may be
# inaccurate" (two lines, lmi.py) on stderr before the one-line error.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: ellipse, a: 0.001, b: 1.5104333250850783, rate: 1.013959479790029}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller:
  rate: 1000.0
  kind: fu2018_adaptive
  fu2018_adaptive: {lmi: {alpha: 0.001}}
physics: {timestep: 0.001}
