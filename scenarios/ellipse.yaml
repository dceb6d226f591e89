# An ellipse (semi-axes 2.5 m and 2 m) whose heading rate d(t) varies between 0.8 and
# 1.25 rad/s: Assumption 1 holds with D = 1.025, T = 0.5125 (chosen from the band), and
# the LMI gain is designed for that band. Shows the law with a time-varying u1d, u̇d, üd.
description: "Ellipse 2.5 m x 2 m, time-varying heading rate 0.8-1.25 rad/s"
duration: 20.0
reference:
  kind: ellipse
  a: 2.5
  b: 2.0
  rate: 1.0
initial_state:
  pose: [3.5, 0.0, 0.5]
expect:
  max_error:
    - {after: 8.0, max: 5.0e-3}
