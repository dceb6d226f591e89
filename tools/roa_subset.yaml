# A subset of sweeps/roa_paper.yaml for timing sweeps end to end (tools/bench_sweep_cli.py
# --sweep tools/roa_subset.yaml --workers 2): the same laws, headings, duration and
# convergence rule, the initial position of O on a 7 x 7 grid over ±6 m (θ = 0 faces +y):
# 2 x 98 runs of 30 s, one chunk of 98 per law and worker, about the batch size of the
# full sweep's chunks when the README's timing of this subset was made (147; the full
# sweep is now in chunks of 441, which a subset this small cannot match: a smaller chunk
# weighs a control step's fixed cost more than the full sweep does).
description: "region of attraction at 48 V, a 7 x 7 subset of sweeps/roa_paper.yaml (the benchmark of tools/bench_sweep_cli.py)"
base: fu2018_circle
set:
  duration: 30.0
  render.enabled: false
  expect.abort_error: 20.0
  expect.max_error: [{after: 20.0, max: 3.0e-3}]
axes:
  - {key: controller.kind, values: [fu2018, fu2018_bounded]}
  - {key: "initial_state.pose[2]", values: [0.0, 3.141592653589793]}
  - {key: "initial_state.pose[0]", linspace: [-6.0, 6.0, 7]}
  - {key: "initial_state.pose[1]", linspace: [-6.0, 6.0, 7]}
combine: product
chunk: 98
