# fuzz: run 0 1 2
# controller.fu2018.gamma = 1.2e167 on the ideal plant: numpy's "RuntimeWarning: overflow
# encountered in scalar multiply" (two lines, fu2018.py lyapunov) on stderr.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller:
  rate: 1000.0
  fu2018: {gamma: 1.1743334354873346e+167}
physics: {timestep: 0.001}
plant: ideal
