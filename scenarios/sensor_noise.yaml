# The paper's circle measured as a real robot would: pose from a localisation sensor with
# 2 mm / 2 mrad noise, body velocity from the wheel encoders (no-slip kinematics) with
# 0.2 rad/s motor-speed noise, currents with 20 mA noise. Seeded: the run is repeatable.
description: "Paper's circle, noisy pose/encoder/current measurements (seeded)"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
controller:
  perfect_state: false
sensor_noise:
  seed: 7
  pose: [0.002, 0.002, 0.002]
  motor_speed: 0.2
  current: 0.02
expect:
  max_error:
    - {after: 8.0, max: 2.0e-2}
