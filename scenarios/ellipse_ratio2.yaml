# An ellipse with semi-axis ratio 2 (2 m x 1 m at 0.8 rad/s): the heading rate varies
# 0.4-1.6 rad/s, so Assumption 1 needs T = 0.7 (D = 1), and the LMI (23) with W ⪰ I has
# gains only up to α 0.27: lmi.alpha: auto (the default) designs at 0.5 with the fallback
# W ⪰ μI, K = (−4.72, −11.28) (docs/theory.md §4). The robot starts at rest on the
# reference point, facing π/2 away from the reference's heading. fu2018_bounded converges;
# the paper's law (same design) runs off from here. Measured over four headings:
# docs/studies/beyond_the_paper/study.md (block ellipse_headings).
description: "Ellipse 2 m x 1 m (heading rate 0.4-1.6 rad/s), π/2 heading error, bounded law"
duration: 20.0
reference: {kind: ellipse, a: 2.0, b: 1.0, rate: 0.8}
initial_state:
  pose: [2.0, 0.0, 1.5707963267948966]
controller:
  kind: fu2018_bounded
  fu2018_bounded:
    lmi: {alpha: auto}
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
