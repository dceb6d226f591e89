# The paper's scenario (fu2018_circle.yaml) under a 12 V supply and an 8 A driver current
# limit, with the saturation-aware law fu2018_bounded (docs/beyond-the-paper.md). The
# circle's back-EMF alone nearly fills the 12 V. The paper's law asks far more here and is
# clipped (supply_12v.yaml: the 3:1-gear workaround). This law bounds what each level demands: its kinematic level keeps the
# demanded wheel speeds within 98 % of what the supply can drive, the current command
# within the back-EMF headroom and the limit, and it sends its voltage (48) held within
# the window that keeps |V| ≤ supply and the next current within the limit. The record's
# V is its ask, (48) before that window, which is not bounded (max_voltage would bound
# it): the window is its own clip. What the law guarantees is the current: max_current is
# the 8 A limit plus the window's one approximation (ω constant over a period; < 0.01 A,
# tests/test_beyond_paper.py). Measured, both laws, and how often the window acts:
# docs/studies/beyond_the_paper/study.md (blocks bounded_12v, window_12v_8a);
# tests/test_beyond_paper.py checks |V applied| ≤ 12 V and |I| at every step.
description: "Paper's circle at 12 V / 8 A with the saturation-aware law: converges"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
motors:
  supply: 12.0
  current_limit: 8.0
controller:
  kind: fu2018_bounded
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
    - {after: 15.0, max: 3.0e-3}
  max_current: 8.01
