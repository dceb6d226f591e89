# scenarios/realistic_full.yaml (the data-sheet robot with every realism element on; see
# its comment and docs/realistic-robot.md) with the saturation-aware law fu2018_bounded
# (docs/beyond-the-paper.md), which keeps its current command within the driver's
# current limit and its voltage within the supply itself, instead of leaving the limit to
# the driver's chopper. Every value is derived by tools/datasheet_robot.py
# (tests/test_datasheet_robot.py checks they match).
# Initial pose (x, y, θ) with θ = 0 facing +y: 0.3 m outside the circle's start point
# (1, 0, 0), heading 0.3 rad off.
# Measured (MuJoCo, 1 kHz): max |e| 4.25e-3 after 8 s (fu2018 on the same robot: 4.34e-3);
# peak |V| asked 9.88 V, applied 9.73 V; peak |I| 2.754 A against the 2.75 A limit.
# Bounds: max_error is the error of this run with the friction doubled (wheel_damping ×
# 2, a gearbox at the bad end of its spread: 7.45e-3), rounded up to 2 digits;
# max_current is the limit plus the law's one approximation of its current window
# (ω held over a period, < 0.01 A; tests/test_beyond_paper.py), as in bounded_12v.yaml.
description: "Realistic robot, every realism element on, saturation-aware law fu2018_bounded"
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
  kind: fu2018_bounded
  rate: 1000.0
  perfect_state: false
realism:
  - {kind: battery, v_full: 12.6, v_empty: 9.6, r_internal: 0.03, capacity: 2.2, soc0: 0.5}
  - {kind: driver, r_on: 0.1, pwm_frequency: 20000.0, dead_time: 5.0e-7}
  - {kind: latency, steps: 1}
  - {kind: encoders, cpr: 64, shaft: motor, window: 10}
  - {kind: current_sensor, gain_error: 0.03, offset: 0.02, noise: 0.01, bits: 12,
     full_scale: 6.0, cutoff: 2000.0, seed: 1}
expect:
  max_error:
    - {after: 8.0, max: 7.5e-3}
  max_current: 2.76
