# A large initial error: the robot at rest at the origin facing −x; the reference a circle
# of radius 3 m about (4, −1) at 1 rad/s (3 m/s), starting at (7, −1): 7.1 m and π/2 rad
# off. Default 48 V supply, a 10 A driver current limit (about 1 g of traction). The
# paper's law ignores the limit (it asks kilovolts). fu2018_bounded keeps |V| ≤ 48 V, |I| ≤ 10 A and the demanded
# speed corrections within 3 m/s, takes its chained coordinates about the circle's centre
# (the paper's law, and the chained form, depend on the world origin), and converges.
# Measured, both laws, over more headings and rates, and how often the window acts:
# docs/studies/beyond_the_paper/study.md (blocks large_error, large_error_wide,
# window_large_error); tests/test_beyond_paper.py checks |I| at every step.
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
