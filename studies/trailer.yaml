# The paper's "class" (issue 20): the robot towing one or two on-axle trailers, tracked
# through the n-state chained form (n = 4, 5) by fu2018_trailer, beside the robot's own
# laws that do not know the trailer is there. docs/trailer.md explains; docs/studies.md
# describes the format.
#   nh-mj study studies/trailer.yaml --out docs/studies/trailer   # about 15 min of CPU
#   nh-mj study studies/trailer.yaml --short                      # CI, under a minute
description: "The robot towing trailers: the paper's law on the n-state chained form"
prose: >-
  The robot of models/diffdrive tows a passive trailer hitched at its axle midpoint
  (models/diffdrive_trailer). Its reference (scenarios/trailer_sine.yaml) is generated in
  the train's 4-state chained form: the trailer's axle advances along +y at 0.6 m/s,
  snaking about x = 0 (θ = 0 faces +y). fu2018_trailer is the paper's law on that chained
  form, at the actuator level: LMI gain of order 4, backstepping through the train's
  state-dependent inertia to the currents and to the voltages. kanayama and
  jiang_nijmeijer are laws of the robot alone: given the same tractor path (the tractor's
  pose along the train's reference), they track it as if no trailer were there, on the
  robot towing it and on the robot without it. Every error is the tractor's pose error
  (m, m, rad) over t >= the scenario's expect time, {runs.with_trailer.expect_time_s:g} s.
metrics: [max_e, rms_e, settling_1e3, peak_V_asked, peak_I, energy_J]
runs:
  - id: with_trailer
    description: "MuJoCo, one trailer: the chained sine from 0.33 m aside, at rest"
    compare: trailer_sine
    laws: [fu2018_trailer, kanayama, jiang_nijmeijer]
    set: {render.enabled: false}
    prose: >-
      The same tractor path for every law. fu2018_trailer sees the train (its chained
      state); the robot's laws see the tractor alone, and the trailer's inertia and drag
      are, to them, a disturbance.
  - id: without_trailer
    description: "MuJoCo, the same robot without its trailer, the same tractor path"
    compare: trailer_sine
    laws: [kanayama, jiang_nijmeijer, fu2018_trailer]
    set: {render.enabled: false, robot.model: diffdrive}
    prose: >-
      The robot's laws on the robot they were designed for, tracking the same path:
      what the trailer costs them. fu2018_trailer is refused here (no trailer to track).
  - id: hitch_roa
    description: "MuJoCo: fu2018_trailer from initial hitch angles over ±1.4 rad"
    sweep: ../sweeps/trailer_roa.yaml
    laws: [fu2018_trailer]
    labels: {"initial_state.hitch[0]": "φ1(0) (rad)"}
    short:
      axes: [{key: "initial_state.hitch[0]", values: [-1.4, 1.4]}]
  - id: ideal_sine
    description: "The ideal plant, one trailer: the same reference at two control rates"
    compare: trailer_sine
    laws: [fu2018_trailer]
    set: {plant: ideal, render.enabled: false, duration: 20.0,
          expect.max_error: [{after: 16.0, max: 2.5e-4}]}
    axes: [{key: controller.rate, values: [500.0, 1000.0]}]
    labels: {controller.rate: "control rate (Hz)"}
    prose: >-
      Without the contacts' creep what is left once the start is forgotten (here judged
      after 16 s of 20) is the zero-order hold's: the voltages at the reference vary, and
      holding each over a control period leaves a residual error.
  - id: ideal_line
    description: "The ideal plant, two trailers (n = 5): the chained straight line at 1 m/s"
    compare: trailer2_line_ideal
    laws: [fu2018_trailer]
    prose: >-
      On the chained form's straight line the voltages at the reference are constant, the
      hold is exact there, and the error falls to the integrator's tolerance.
claims:
  - id: train_tracks
    text: "fu2018_trailer tracks the chained sine on MuJoCo within the scenario's bound"
    source: {paper: "title and §III: the design holds for the class of chained systems"}
    criterion: {metric: max_e, runs: [with_trailer], laws: [fu2018_trailer], op: "<=",
                threshold: 2.5e-4}
    prose: >-
      The bound is the scenario's: the contact-creep floor it predicts from the paper's
      scenario (tests/test_scenarios.py checks the prediction against the run) with
      room. The worst error is {claims.train_tracks.value:.3g}.
  - id: unaware_worse
    text: "the robot's laws, unaware of the trailer, are at least 10 times further from the path"
    source: ours
    criterion: {metric: max_e, runs: [with_trailer], laws: [kanayama, jiang_nijmeijer],
                op: ">=", threshold: 10.0, against: fu2018_trailer}
    prose: >-
      The smallest ratio of their max |e| to fu2018_trailer's is
      {claims.unaware_worse.value:.3g}. The claims below say how much of that is the
      trailer.
  - id: kanayama_with
    text: "kanayama, towing the trailer unaware of it, tracks the path within the bound"
    source: ours
    criterion: {metric: max_e, runs: [with_trailer], laws: [kanayama], op: "<=",
                threshold: 2.5e-4}
  - id: kanayama_without
    text: "kanayama, on the robot without the trailer, tracks the same path within the bound"
    source: ours
    criterion: {metric: max_e, runs: [without_trailer], laws: [kanayama], op: "<=",
                threshold: 2.5e-4}
    prose: >-
      {claims.kanayama_with.value:.3g} with the trailer, {claims.kanayama_without.value:.3g}
      without: the trailer costs kanayama little. Its error is its own: a kinematic law
      through a PI wheel-speed loop on a path whose curvature keeps changing, where the
      actuator-level law feeds the reference's accelerations forward.
  - id: jiang_with
    text: "jiang_nijmeijer, towing the trailer unaware of it, tracks the path within the bound"
    source: ours
    criterion: {metric: max_e, runs: [with_trailer], laws: [jiang_nijmeijer], op: "<=",
                threshold: 2.5e-4}
  - id: jiang_without
    text: "jiang_nijmeijer, on the robot without the trailer, tracks the same path within the bound"
    source: ours
    criterion: {metric: max_e, runs: [without_trailer], laws: [jiang_nijmeijer], op: "<=",
                threshold: 2.5e-4}
    prose: >-
      {claims.jiang_with.value:.3g} with the trailer, {claims.jiang_without.value:.3g}
      without: with its default gains it stays far from this path, trailer or not.
  - id: hitch_region
    text: "fu2018_trailer converges from every initial hitch angle within ±1.4 rad"
    source: ours
    criterion: {metric: max_e, runs: [hitch_roa], laws: [fu2018_trailer], op: "<=",
                threshold: 2.5e-4}
    prose: >-
      {claims.hitch_region.passed} of {claims.hitch_region.count} starts converge; the
      worst error of those that do is {claims.hitch_region.value:.3g}. A start that does
      not jackknifes: the train leaves the chained form's domain (a hitch at π/2) and the
      run stops there, with the reason in its row.
  - id: hitch_supply
    text: "from every initial hitch angle within ±1.4 rad, fu2018_trailer asks no more than the 48 V supply"
    source: ours
    criterion: {metric: peak_V_asked, runs: [hitch_roa], laws: [fu2018_trailer], op: "<=",
                threshold: 48.0}
    prose: >-
      The law knows no supply: from a strongly bent start it asks kilovolts, which the
      supply clips; the rows that did not pass are those starts, and the runs that still
      converged did so with the voltage clipped.
  - id: hold_500
    text: "on the ideal plant at 500 Hz the error left is below MuJoCo's bound"
    source: ours
    criterion: {metric: max_e, runs: [ideal_sine], where: {controller.rate: 500.0},
                op: "<=", threshold: 2.5e-4}
  - id: hold_1000
    text: "on the ideal plant at 1 kHz the error left is below MuJoCo's bound"
    source: ours
    criterion: {metric: max_e, runs: [ideal_sine], where: {controller.rate: 1000.0},
                op: "<=", threshold: 2.5e-4}
    prose: >-
      {claims.hold_500.value:.3g} at 500 Hz, {claims.hold_1000.value:.3g} at 1 kHz, against
      {claims.train_tracks.value:.3g} on MuJoCo: on this reference the contacts' creep, not
      the sampled law, sets the floor.
  - id: line_n5
    text: "with two trailers (n = 5) the error on the ideal plant falls below 1e-8"
    source: {paper: "Remarks 5–6 (asymptotic tracking), for n = 5"}
    criterion: {metric: max_e, runs: [ideal_line], laws: [fu2018_trailer], op: "<=",
                threshold: 1.0e-8}
    prose: "The worst error over the last second is {claims.line_n5.value:.3g}."
short:
  # 0.2 s runs judged after 0.1 s: a smoke run of every block
  set: {duration: 0.2, expect.max_error: [{after: 0.1, max: 1.0}]}
