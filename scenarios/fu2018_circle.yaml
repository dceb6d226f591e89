# The paper's section IV: circle of radius 2 m at 1 rad/s, qd = (2 cos t, 2 sin t, t),
# from q(0) = (3, 0, 0.5) at rest, on the MuJoCo robot with contact wheels and the C
# DC-motor plugin. The controller runs at 1 kHz on the model's nominal parameters.
# On the ideal model the error falls to machine precision; here it settles at ~1.2 mm,
# the sideways creep of MuJoCo's soft wheel contacts on a turn (models/diffdrive/README.md).
description: "Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)"
duration: 20.0
reference:
  kind: circle
  radius: 2.0
  rate: 1.0
initial_state:
  pose: [3.0, 0.0, 0.5]
controller:
  rate: 1000.0
physics:
  timestep: 0.001
render:
  enabled: true
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
  max_voltage: 20.0
