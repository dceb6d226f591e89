# The paper's circle with wheel-bearing damping of 0.001 N·m·s/rad that the controller's
# model does not have (the paper's (50) has no friction). At 40 rad/s each wheel loses
# 0.04 N·m, which the non-adaptive law cannot integrate away: a steady error of ~1.2 cm
# remains, like a wrong back-EMF constant. Measure it here rather than hide it.
description: "Paper's circle with unmodelled wheel-bearing damping (steady error)"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
robot:
  wheel_damping: 0.001
expect:
  max_error:
    - {after: 8.0, max: 2.0e-2}
