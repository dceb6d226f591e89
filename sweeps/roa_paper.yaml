# Region of attraction of the paper's law and of the saturation-aware fu2018_bounded at
# the default 48 V supply: the initial position of O on a 21 x 21 grid over ±6 m around
# the circle's centre, headings 0 and π (θ = 0 faces +y), the circle of radius 2 m at
# 1 rad/s. 2 x 882 runs of 30 s on MuJoCo. A run converged when max |e_i| stays below
# 3e-3 (m, rad; the contact-creep floor is 1.2e-3) over its last 10 s: the region of
# attraction, not the speed of convergence (the bounded law, slower from far away, needs
# more than the paper's 8 s from the far corners).
description: region of attraction at 48 V over the initial x, y and heading
base: fu2018_circle
set:
  duration: 30.0
  render.enabled: false
  expect.abort_error: 20.0
  expect.max_error: [{after: 20.0, max: 3.0e-3}]
axes:
  - {key: controller.kind, values: [fu2018, fu2018_bounded]}
  - {key: "initial_state.pose[2]", values: [0.0, 3.141592653589793]}
  - {key: "initial_state.pose[0]", linspace: [-6.0, 6.0, 21]}
  - {key: "initial_state.pose[1]", linspace: [-6.0, 6.0, 21]}
combine: product
# Four chunks of 441 runs, two of each law: each of 2 workers takes one of each, so both
# carry the same work, and each control step's fixed cost in numpy calls (whatever a
# chunk's size: tools/bench_batch_laws.py --n) is spread over 441 robots (docs/sweeps.md).
chunk: 441
