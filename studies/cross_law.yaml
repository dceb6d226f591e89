# Every law of the robot where the paper does not go: all initial headings at 48 V and at
# 24 V, the 7 m off-centre start, the controller's Ka off by ±20 %. Favourable and
# unfavourable results side by side; docs/studies.md describes the format.
#   nh-mj study studies/cross_law.yaml --out docs/studies/cross_law   # about 10 min
#   nh-mj study studies/cross_law.yaml --short                        # CI, about 20 s of CPU
description: "Every law of the robot across the initial heading, the supply, a far start and a Ka error"
prose: >-
  Each of the robot's six laws (fu2018_trailer, the law of the robot towing a trailer,
  has its own study, docs/studies/trailer) runs the paper's circle (scenarios/fu2018_circle.yaml) from the
  paper's start position over the initial heading θ0 (θ = 0 faces +y) at the default
  supply and at half of it (heading_48v, heading_24v); from the far, off-centre start of
  scenarios/large_initial_error.yaml, with its current limit (far_start); and from the
  paper's start with the controller's Ka too low and too high (ka_mismatch). A law
  converges where max_e, the largest max_i |e_i| after the scenario's expect time, is
  within the scenario's bound (each claim's criterion). The heading and Ka sweeps are
  shorter than the scenario (their `duration` is set below) and judged from the same
  expect time, {runs.heading_48v.expect_time_s:g} s; the far start runs its scenario's
  full duration. The claims state what was expected; the verdicts, and the rows that did
  not pass, what was measured.
metrics: [max_e, peak_V_asked, clipped_s, peak_I]
runs:
  - id: heading_48v
    description: the paper's circle over the initial heading θ0, 48 V supply
    sweep: &heading
      base: fu2018_circle
      set: {duration: 12.0, render.enabled: false, expect.max_voltage: null}
      axes:
        - {key: "initial_state.pose[2]", linspace: [-3.141592653589793, 3.141592653589793, 9]}
      chunk: 64
    laws: &robot_laws [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque, jiang_nijmeijer, kanayama]
    set: {motors.supply: 48.0}
    short: &short_heading
      axes: [{key: "initial_state.pose[2]", values: [0.0, 1.5707963267948966]}]
  - id: heading_24v
    description: the paper's circle over the initial heading θ0, 24 V supply
    sweep: *heading
    laws: *robot_laws
    set: {motors.supply: 24.0}
    short: *short_heading
  - id: far_start
    description: the 7 m, π/2 off-centre start of large_initial_error, 48 V, 10 A
    compare: large_initial_error
    laws: *robot_laws
    set: {render.enabled: false}
    short: {laws: [fu2018_bounded]}
  - id: ka_mismatch
    description: the paper's circle and start, the controller's Ka × 0.8 and × 1.2, 48 V
    sweep:
      base: fu2018_circle
      set: {duration: 12.0, render.enabled: false, expect.max_voltage: null}
      axes: [{key: controller.model_mismatch.Ka, values: [0.8, 1.2]}]
    laws: *robot_laws
claims:
  # over the initial heading, 48 V: the paper's scenario bound, 3 mm after 8 s
  - {id: h48_fu2018, text: "the paper's law converges from every initial heading at 48 V",
     source: {paper: "§V, Remarks 5–6 (asymptotic tracking; shown from one start only)"},
     criterion: {metric: max_e, runs: [heading_48v], laws: [fu2018], op: "<=", threshold: 3.0e-3}}
  - {id: h48_fu2018_torque, text: "fu2018_torque converges from every initial heading at 48 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_48v], laws: [fu2018_torque], op: "<=", threshold: 3.0e-3}}
  - {id: h48_fu2018_bounded, text: "fu2018_bounded converges from every initial heading at 48 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_48v], laws: [fu2018_bounded], op: "<=", threshold: 3.0e-3}}
  - {id: h48_fu2018_adaptive, text: "fu2018_adaptive converges from every initial heading at 48 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_48v], laws: [fu2018_adaptive], op: "<=", threshold: 3.0e-3}}
  - {id: h48_kanayama, text: "kanayama converges from every initial heading at 48 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_48v], laws: [kanayama], op: "<=", threshold: 3.0e-3}}
  - {id: h48_jiang_nijmeijer, text: "jiang_nijmeijer converges from every initial heading at 48 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_48v], laws: [jiang_nijmeijer], op: "<=", threshold: 3.0e-3}}
  # over the initial heading, 24 V
  - {id: h24_fu2018, text: "the paper's law converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [fu2018], op: "<=", threshold: 3.0e-3}}
  - {id: h24_fu2018_torque, text: "fu2018_torque converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [fu2018_torque], op: "<=", threshold: 3.0e-3}}
  - {id: h24_fu2018_bounded, text: "fu2018_bounded converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [fu2018_bounded], op: "<=", threshold: 3.0e-3}}
  - {id: h24_fu2018_adaptive, text: "fu2018_adaptive converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [fu2018_adaptive], op: "<=", threshold: 3.0e-3}}
  - {id: h24_kanayama, text: "kanayama converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [kanayama], op: "<=", threshold: 3.0e-3}}
  - {id: h24_jiang_nijmeijer, text: "jiang_nijmeijer converges from every initial heading at 24 V",
     source: ours,
     criterion: {metric: max_e, runs: [heading_24v], laws: [jiang_nijmeijer], op: "<=", threshold: 3.0e-3}}
  # the far start: its scenario's bound, 6 mm after 8 s
  - {id: far_bounded, text: "fu2018_bounded converges from the 7 m start within 10 A",
     source: ours,
     criterion: {metric: max_e, runs: [far_start], laws: [fu2018_bounded], op: "<=", threshold: 6.0e-3}}
  - {id: far_fu2018, text: "the paper's law does not converge from the 7 m start",
     source: ours, verdict: none,
     criterion: {metric: max_e, runs: [far_start], laws: [fu2018], op: "<=", threshold: 6.0e-3}}
  - {id: far_all, text: "every law converges from the 7 m start",
     source: ours,
     criterion: {metric: max_e, runs: [far_start], op: "<=", threshold: 6.0e-3},
     prose: "The rows that did not pass name the laws that lose the circle from the far start."}
  # Ka off by ±20 %: the paper's bound again
  - {id: ka_fu2018, text: "the paper's law keeps the 3 mm bound with Ka off by ±20 %",
     source: {paper: "§II–III: the parameters are known (no robustness is claimed)"},
     criterion: {metric: max_e, runs: [ka_mismatch], laws: [fu2018], op: "<=", threshold: 3.0e-3}}
  - {id: ka_adaptive, text: "fu2018_adaptive keeps the 3 mm bound with Ka off by ±20 %",
     source: ours,
     criterion: {metric: max_e, runs: [ka_mismatch], laws: [fu2018_adaptive], op: "<=", threshold: 3.0e-3}}
  - {id: ka_all, text: "most runs (80 % or more) keep the 3 mm bound with Ka off by ±20 %",
     source: ours, verdict: "fraction >= 0.8",
     criterion: {metric: max_e, runs: [ka_mismatch], op: "<=", threshold: 3.0e-3},
     prose: "{claims.ka_all.passed} of {claims.ka_all.count} runs keep the bound; the worst error is {claims.ka_all.value:.3g} (m or rad)."}
figures:
  - id: heading_48v
    run: heading_48v
    metric: max_e
    claim: h48_fu2018
    caption: "Every law over the initial heading at 48 V: max |e| after 8 s (the dashed line: the paper's scenario's 3 mm)"
  - id: heading_24v
    run: heading_24v
    metric: max_e
    claim: h24_fu2018
    caption: "The same at 24 V"
  - id: heading_48v_ask
    run: heading_48v
    metric: peak_V_asked
    caption: "Every law over the initial heading at 48 V: the peak ask, before the supply's clip"
short:
  # 1 s runs judged after 0.5 s, two laws (one from the far start), two headings: a
  # smoke run of every block
  set: {duration: 1.0, expect.max_error: [{after: 0.5, max: 3.0e-3}]}
  laws: [fu2018_bounded, kanayama]
