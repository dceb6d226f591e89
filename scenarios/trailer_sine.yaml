# The paper's "class" (issue 20): the robot towing one on-axle trailer
# (models/diffdrive_trailer) on MuJoCo, tracked through the 4-state chained form by the
# paper's law at the actuator level (controller fu2018_trailer, docs/theory.md "The n-state
# law for the tractor–trailer"). The reference is generated in the train's chained
# coordinates: the trailer's axle advances along +y at u1d = 0.6 m/s, snaking ±0.37 m about
# x = 0 with a period of 10.5 s (hitch angle up to 0.17 rad). The train starts at rest and
# straight (hitch 0), the tractor at (0, 0.3) facing +y (θ = 0 faces +y): 0.33 m beside,
# 0.2 m behind and 0.17 rad off its reference pose. The record's q, qd and e are the
# tractor's; the trailer's heading, the hitch angle and the chained error y are the law's
# diagnostics. The error floor is the soft wheel contacts' sideways creep, c v θ̇ with
# c = 0.99 ms (models/diffdrive/README.md): 1.4e-4 m/s at the reference's v0 = 0.63 m/s
# and |θ̇0| <= 0.23 rad/s, 14 times less than on the paper's circle (2 m/s · 1 rad/s),
# whose creep of 2.0e-3 m/s leaves 1.2e-3 m: scaled, 8.7e-5 m here (measured 8.5e-5 m).
description: "Robot towing a trailer: chained sine at 0.6 m/s, from 0.33 m aside at rest"
duration: 14.0
robot:
  model: diffdrive_trailer
reference:
  kind: chained_sine
  d: [0.5]
  speed: 0.6
  amplitude: 0.2
  omega: 0.6
initial_state:
  pose: [0.0, 0.3, 0.0]
controller:
  kind: fu2018_trailer
  rate: 1000.0
render:
  enabled: true
  camera: top
expect:
  max_error:
    - {after: 10.0, max: 2.5e-4}
  max_voltage: 20.0
