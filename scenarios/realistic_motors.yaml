# The realistic robot (docs/realistic-robot.md) with only its motors real: two Pololu
# "50:1 Metal Gearmotor 37Dx70L mm 12V with 64 CPR Encoder" on models/diffdrive_small,
# every value below derived from the data sheet by tools/datasheet_robot.py (its --yaml
# prints them; tests/test_datasheet_robot.py checks they match). The gearbox's no-load
# friction (the free-run current) is the wheel damping, unknown to the law. Ideal sensing:
# the law reads the true state. Supply: the motors' rated 12 V; the current limit is told
# to the laws (fu2018 ignores it) and not enforced (no driver element).
# Reference: circle r = 1 m at 0.5 rad/s, outer wheel at about half the 12 V top speed.
# Initial pose (x, y, θ) with θ = 0 facing +y: 0.3 m outside the circle's start point
# (1, 0, 0), heading 0.3 rad off.
# Measured (MuJoCo, 1 kHz, fu2018): max |e| 2.68e-3 after 8 s, steady, almost all from
# the unknown friction (2.7e-4 with wheel_damping 0: the contact creep); peak |V| asked
# 13.5 V (clipped to 12 V for 0.039 s); peak |I| 5.09 A.
# Bounds: max_error is the error of this run with the friction doubled (wheel_damping ×
# 2, a gearbox at the bad end of its spread: 5.12e-3), rounded up to 2 digits; max_current
# is the DRV8874's 6 A peak, which a real build must not exceed.
# nh-mj compare (max |e| after 8 s): fu2018 2.7e-3, fu2018_bounded 2.7e-3 (peak I 2.75 A),
# kanayama 1.8e-3, fu2018_adaptive 3.1e-2, fu2018_torque 3.1e-2, jiang_nijmeijer 4.8e-2.
description: "Realistic robot (Pololu 37D 50:1 gearmotors, data sheet): real motors, ideal sensing"
duration: 15.0
robot:
  model: diffdrive_small
  wheel_damping: 0.0035756
reference: {kind: circle, radius: 1.0, rate: 0.5}
initial_state:
  pose: [1.3, 0.0, 0.3]
motors: {L: 0.00218182, R: 2.18182, Ka: 0.0110425, KN: 0.00748871, gear: 50.0, supply: 12.0,
         current_limit: 2.75}
controller:
  rate: 1000.0
expect:
  max_error:
    - {after: 8.0, max: 5.2e-3}
  max_current: 6.0
