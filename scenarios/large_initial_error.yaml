# A large initial error: the robot at rest at the origin facing −x; the reference a circle
# of radius 3 m about (4, −1) at 1 rad/s (3 m/s), starting at (7, −1): 7.1 m and π/2 rad
# off. Default 48 V supply, a 10 A driver current limit (about 1 g of traction). The
# paper's law asks up to 1.6 kV and draws 67 A, and is still 4.3 m off at 20 s (6.1 m at
# worst over the last 5 s). fu2018_bounded keeps |V| ≤ 48 V, |I| ≤ 10 A and the demanded
# speed corrections within 3 m/s, takes its chained coordinates about the circle's centre
# (the paper's law, and the chained form, depend on the world origin), and converges.
# Measured (MuJoCo, 1 kHz): max |e| 0.18 after 5 s, 2.59e-3 after 8 s, 1.81e-3 after 15 s
# (the contact creep at 3 m/s); peak |I| 10.00 A; peak |V| asked 34.1 V, applied 31.6 V:
# its voltage window acts at 486 of 20001 steps (2.4 %, for the current limit: the ask
# never exceeds the supply), between 0.012 s and 3.567 s (python tools/bounded_clamp.py;
# tests/test_beyond_paper.py checks |I| at every step).
description: "7 m / π/2 initial error, circle about (4, -1), 10 A: the bounded law converges"
duration: 20.0
reference: {kind: circle, radius: 3.0, rate: 1.0, center: [4.0, -1.0]}
initial_state:
  pose: [0.0, 0.0, 1.5707963267948966]
motors:
  current_limit: 10.0
controller:
  kind: fu2018_bounded
expect:
  max_error:
    - {after: 8.0, max: 6.0e-3}
    - {after: 15.0, max: 4.0e-3}
