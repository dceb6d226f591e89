# The ellipse of ellipse.yaml with a 3 kg payload dropped onto the chassis at t = 6 s,
# 0.1 m ahead of O. The controller is not told: its model keeps the nominal mass and
# inertia, and the payload's offset adds the Coriolis/centrifugal terms the paper's model
# (50) leaves out. On the ellipse the speed varies, so the extra mass matters (on the
# circle at steady speed it would not). Shows the non-adaptive law settling to a larger,
# bounded error.
description: "Ellipse, unannounced 3 kg payload 0.1 m ahead of O at t = 6 s"
duration: 20.0
reference: {kind: ellipse, a: 2.5, b: 2.0, rate: 1.0}
initial_state:
  pose: [3.5, 0.0, 0.5]
disturbances:
  - {kind: payload_step, t: 6.0, mass: 3.0, offset: [0.0, 0.1, 0.05]}
expect:
  max_error:
    - {after: 8.0, max: 2.5e-1}
