# The realistic robot (docs/realistic-robot.md) with every realism element on: two Pololu
# "50:1 Metal Gearmotor 37Dx70L mm 12V with 64 CPR Encoder" on models/diffdrive_small, a
# 3S 2200 mAh LiPo pack half charged, TI DRV8874 drivers (r_on: one switch, half its
# high + low side figure) enforcing the current limit, one period of latency, the 64-CPR
# motor-shaft encoders (speed over a 10 ms window) and the current sensor. Every value is
# derived by tools/datasheet_robot.py (its --yaml prints them; tests/test_datasheet_robot.py
# checks they match). The supply is the pack's full-charge voltage, the bus is the pack.
# The gearbox's no-load friction is the wheel damping, unknown to the law. The law sees
# the true pose (scenarios/realistic_estimated.yaml has it estimate it) and the encoders'
# speeds.
# Reference: circle r = 1 m at 0.5 rad/s. Initial pose (x, y, θ) with θ = 0 facing +y:
# 0.3 m outside the circle's start point (1, 0, 0), heading 0.3 rad off.
# Measured (MuJoCo, 1 kHz, fu2018): max |e| 4.34e-3 after 8 s; peak |V| asked 10.4 V,
# applied 10.3 V (the bus); peak |I| 2.84 A (the driver's limit is 2.75 A: its window
# holds the sampled current, not every step's).
# Bounds: max_error is the error of this run with the friction doubled (wheel_damping ×
# 2, a gearbox at the bad end of its spread: 7.37e-3), rounded up to 2 digits; max_current
# is the DRV8874's 6 A peak.
# nh-mj compare (max |e| after 8 s): fu2018 4.4e-3, fu2018_bounded 4.2e-3 (peak I 2.75 A),
# kanayama 1.7e-3, jiang_nijmeijer 4.7e-2, fu2018_adaptive 6.3e-2, fu2018_torque 0.16.
description: "Realistic robot (Pololu 37D 50:1, DRV8874, 3S LiPo): every realism element on"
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
  - {kind: current_sensor, gain_error: 0.03, offset: 0.02, noise: 0.01, bits: 12,
     full_scale: 6.0, cutoff: 2000.0, seed: 1}
expect:
  max_error:
    - {after: 8.0, max: 7.4e-3}
  max_current: 6.0
