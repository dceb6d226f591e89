# The region of attraction of fu2018 and fu2018_bounded at 48 V over the initial position
# and heading (sweeps/roa_paper.yaml: 2 x 882 runs), judged twice (issue 17): how large
# the region is (late: over t >= 20 s of 30, the sweep's own rule) and how fast the law
# converges (over t >= 8 s of 20, the shipped scenarios' rule), with how many runs
# diverged, and how many the supply clipped.
#   nh-mj study studies/region_of_attraction.yaml --out docs/studies/region_of_attraction --workers 2
#   nh-mj study studies/region_of_attraction.yaml --short     # CI
# The sweep's map (with the reference path): runs/studies/region_of_attraction/roa/map.png.
description: "The region of attraction at 48 V: how large it is, and how fast each law converges"
prose: >-
  The paper's circle (r = 2 m about the origin at 1 rad/s, 48 V), from starts at rest on a
  21 x 21 grid of initial positions x0, y0 over ±6 m, facing θ0 = 0 (+y) or π (−y) (θ = 0
  faces +y). Block `roa` judges each run as sweeps/roa_paper.yaml does: max |e| over
  t >= 20 s of 30 s within 3e-3, the region. Block `roa_8s` judges the same starts as the
  shipped scenarios do: within 3e-3 over t >= 8 s of 20 s, the convergence time. A start
  that converges late but not by 8 s belongs to the region and still fails the scenarios'
  criterion: both are reported. The paper's law knows no supply: where its ask exceeds
  48 V the driver clips it (clipped_s > 0, counted per block under "How the runs ended").
  The sweeps run the laws' vectorised forms (a sweep's default), which differ from the
  scalar forms of `nh-mj run` by ulps; near the region's edge, where the supply clips the
  paper's law for most of a run, such ulps can decide a start's outcome
  (docs/sweeps.md, docs/studies/beyond_the_paper/study.md block large_error_vectorised):
  the edge is uncertain by that much. The sweep's own map of block `roa`, drawn from its
  results.parquet with the reference path:
  ![the region of attraction at 48 V](../../figures/sweeps/roa_paper_map.png)
metrics: [max_e, settling_1e3, peak_V_asked, clipped_s, peak_I]
runs:
  - id: roa
    description: "the region: max |e| over t ≥ 20 s of 30 s"
    sweep: ../sweeps/roa_paper.yaml
    short:
      axes:
        - {key: "initial_state.pose[2]", values: [0.0]}
        - {key: "initial_state.pose[0]", values: [-6.0, 3.0]}
        - {key: "initial_state.pose[1]", values: [0.0]}
  - id: roa_8s
    description: "the convergence time: the same starts, max |e| over t ≥ 8 s of 20 s (the shipped scenarios' criterion)"
    sweep: ../sweeps/roa_paper.yaml
    set: {duration: 20.0, expect.max_error: [{after: 8.0, max: 3.0e-3}]}
    short:
      axes:
        - {key: "initial_state.pose[2]", values: [0.0]}
        - {key: "initial_state.pose[0]", values: [-6.0, 3.0]}
        - {key: "initial_state.pose[1]", values: [0.0]}
claims:
  - id: region_fu2018
    text: "fu2018 converges (within 3e-3 over t ≥ 20 s) from every start of the grid"
    source: ours
    criterion: {metric: max_e, runs: [roa], laws: [fu2018], op: "<=", threshold: 3.0e-3}
    prose: >-
      {claims.region_fu2018.passed} of {claims.region_fu2018.count} starts converge.
  - id: region_bounded
    text: "fu2018_bounded converges (within 3e-3 over t ≥ 20 s) from every start of the grid"
    source: ours
    criterion: {metric: max_e, runs: [roa], laws: [fu2018_bounded], op: "<=", threshold: 3.0e-3}
    prose: >-
      {claims.region_bounded.passed} of {claims.region_bounded.count} starts converge.
  - id: fast_fu2018
    text: "fu2018 is within 3e-3 after 8 s (the scenarios' criterion) from every start of the grid"
    source: ours
    criterion: {metric: max_e, runs: [roa_8s], laws: [fu2018], op: "<=", threshold: 3.0e-3}
    prose: >-
      {claims.fast_fu2018.passed} of {claims.fast_fu2018.count} starts.
  - id: fast_bounded
    text: "fu2018_bounded is within 3e-3 after 8 s (the scenarios' criterion) from every start of the grid"
    source: ours
    criterion: {metric: max_e, runs: [roa_8s], laws: [fu2018_bounded], op: "<=", threshold: 3.0e-3}
    prose: >-
      {claims.fast_bounded.passed} of {claims.fast_bounded.count} starts. Its bounds trade
      speed for the region: the kinematic corrections are capped (heading_bound,
      speed_bound; docs/beyond-the-paper.md §2.1), so from far starts it takes longer
      than 8 s to arrive.
  - id: within_supply_fu2018
    text: "fu2018 asks no more than the 48 V supply from every start"
    source: ours
    criterion: {metric: peak_V_asked, runs: [roa], laws: [fu2018], op: "<=", threshold: 48.0}
    prose: >-
      {claims.within_supply_fu2018.passed} of {claims.within_supply_fu2018.count} starts;
      the largest ask is {claims.within_supply_fu2018.value:.3g} V, which the driver clips
      to 48 V. The paper's region is measured under that clip.
  - id: within_supply_bounded
    text: "fu2018_bounded asks no more than the 48 V supply from every start"
    source: ours
    criterion: {metric: peak_V_asked, runs: [roa], laws: [fu2018_bounded], op: "<=", threshold: 48.0}
    prose: >-
      Its ask is (48) before its own voltage window; the window, not the driver, keeps
      what it sends within the supply.
short:
  set: {duration: 1.0, expect.max_error: [{after: 0.5, max: 3.0e-3}]}
