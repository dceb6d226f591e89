# A subset of sweeps/roa_paper.yaml for timing sweeps end to end (tools/bench_sweep_cli.py
# --sweep tools/roa_subset.yaml --workers 2): the same laws, headings, duration and
# convergence rule, the initial position of O on a 5 x 5 grid over ±6 m (θ = 0 faces +y):
# 2 x 50 runs of 30 s, in chunks of 25.
description: "region of attraction at 48 V, a 5 x 5 subset of sweeps/roa_paper.yaml (the benchmark of tools/bench_sweep_cli.py)"
base: fu2018_circle
set:
  duration: 30.0
  render.enabled: false
  expect.abort_error: 20.0
  expect.max_error: [{after: 20.0, max: 3.0e-3}]
axes:
  - {key: controller.kind, values: [fu2018, fu2018_bounded]}
  - {key: "initial_state.pose[2]", values: [0.0, 3.141592653589793]}
  - {key: "initial_state.pose[0]", linspace: [-6.0, 6.0, 5]}
  - {key: "initial_state.pose[1]", linspace: [-6.0, 6.0, 5]}
combine: product
chunk: 25
