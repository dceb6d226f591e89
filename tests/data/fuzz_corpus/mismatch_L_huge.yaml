# fuzz: validate 0 2
# controller.model_mismatch.L = 1.8e308: the controller's L·rate is inf, expm1(-0) = -0
# and current_loop_bound (fu2018.py) divided by zero: a ZeroDivisionError traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller:
  rate: 1000.0
  model_mismatch: {L: 1.7976931348623157e+308}
physics: {timestep: 0.001}
