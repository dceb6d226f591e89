# scenarios/realistic_full.yaml with the law seeing an estimated pose instead of the true
# one (docs/realism.md, "Estimated pose"): odometry from the 64-CPR encoders' count
# increments with the yaw rate from a MEMS-class gyro (bias 0.002 rad/s, noise 0.005
# rad/s per sample: assumptions, not a named part's figures), corrected by absolute fixes
# at 10 Hz (a UWB or motion-capture fix: σ 1 cm and 0.01 rad, 50 ms late), fused by the
# complementary filter with gain 0.3. The metrics judge the true pose; pose_seen_err is
# the estimate's own error.
# Bound: 3 cm after 8 s, three times the fixes' σ: the estimate cannot be trusted to better
# than its fixes, and the law tracks the estimate. The error is the estimate's, not the
# law's: with the true pose (realistic_full.yaml) the same robot tracks within its 7.4e-3 bound
# (docs/studies/scenarios/study.md gives both runs' errors).
description: "Realistic robot, every realism element on, its pose estimated (odometry, gyro, 10 Hz fixes)"
duration: 15.0
robot:
  model: diffdrive_small
  wheel_damping: 0.0035756
reference: {kind: circle, radius: 1.0, rate: 0.5}
initial_state:
  pose: [1.3, 0.0, 0.3]
motors: {L: 0.00218182, R: 2.18182, Ka: 0.0110425, KN: 0.00748871, gear: 50.0, supply: 12.6,
         current_limit: 2.75}
controller:
  rate: 1000.0
  perfect_state: false
realism:
  - {kind: battery, v_full: 12.6, v_empty: 9.6, r_internal: 0.03, capacity: 2.2, soc0: 0.5}
  - {kind: driver, r_on: 0.1, pwm_frequency: 20000.0, dead_time: 5.0e-7}
  - {kind: latency, steps: 1}
  - {kind: encoders, cpr: 64, shaft: motor, window: 10}
  - {kind: odometry, gyro: true, gyro_bias: 0.002, gyro_noise: 0.005, seed: 2}
  - {kind: pose_fixes, rate: 10.0, noise: [0.01, 0.01, 0.01], delay: 50,
     gain: [0.3, 0.3, 0.3]}
  - {kind: current_sensor, gain_error: 0.03, offset: 0.02, noise: 0.01, bits: 12,
     full_scale: 6.0, cutoff: 2000.0, seed: 1}
expect:
  max_error:
    - {after: 8.0, max: 3.0e-2}
  max_current: 6.0
