# fuzz: validate 2
# A circle at 2.7e154 rad/s: the LMI's feasibility pre-check (T·floor)² overflowed, an
# OverflowError traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 1.0, rate: 2.681561585988519e+154}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0}
physics: {timestep: 0.001}
