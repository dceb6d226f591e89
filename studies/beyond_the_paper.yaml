# The two laws beyond the paper, fu2018_bounded and fu2018_adaptive, measured and judged
# (issue 17). Their derivations are in docs/beyond-the-paper.md, which types no measured
# number: every one is here, in study.json and the page rendered from it.
#   nh-mj study studies/beyond_the_paper.yaml --out docs/studies/beyond_the_paper
#   nh-mj study studies/beyond_the_paper.yaml --short        # CI
# Poses (x, y, θ): θ = 0 faces +y. Errors are max_i |e_i| (m, m, rad).
description: "Beyond the paper: the saturation-aware law fu2018_bounded and the adaptive law fu2018_adaptive"
prose: >-
  fu2018_bounded keeps the paper's three levels and bounds what each asks (the kinematic
  corrections within the supply's wheel speed, I* within the back-EMF headroom and the
  current limit, the voltage within a window that keeps |V| within the supply and the next
  sampled current within the limit). fu2018_adaptive estimates Ka and R online. Both are
  run on MuJoCo (contact wheels, the C motor plugin, 1 ms steps, the law at 1 kHz) unless a
  block says `plant` = ideal. The model's parameters are those of the paper's scenario
  (docs/studies/paper_claims/study.md, block `model`). docs/beyond-the-paper.md derives
  the laws; this page measures them. Both sides are published: the claims that fail are
  findings, and the rows that did not pass are listed under each claim.
metrics: [max_e, settling_1e2, settling_1e3, peak_V_asked, peak_V_applied, clipped_s, peak_I]
runs:
  # ---------------------------------------------------------------- the bounded law
  - id: circle_48v
    description: "the paper's circle at 48 V: nothing saturates"
    compare: fu2018_circle
    laws: [fu2018, fu2018_bounded]
    set: {render.enabled: false}
  - id: circle_12v
    description: "the paper's circle at 12 V (gear 5: the circle's back-EMF alone needs 11.25 V of the outer wheel)"
    compare: fu2018_circle
    laws: [fu2018, fu2018_bounded]
    set: {render.enabled: false, motors.supply: 12.0}
  - id: bounded_12v
    description: "the paper's circle at 12 V with an 8 A current limit (bounded_12v)"
    compare: bounded_12v
    laws: [fu2018, fu2018_bounded]
  - id: bounded_12v_ideal
    description: "the same on the ideal plant (the paper's model (50)-(52))"
    compare: bounded_12v
    laws: [fu2018_bounded]
    set: {plant: ideal}
  - id: large_error
    description: "a large initial error: 7.1 m and π/2 off a 3 m circle about (4, −1) at 1 rad/s, 10 A (large_initial_error)"
    compare: large_initial_error
    laws: [fu2018, fu2018_bounded]
  - id: large_error_late
    description: "the same, judged over t ≥ 15 s"
    compare: large_initial_error
    laws: [fu2018, fu2018_bounded]
    set: {expect.max_error: [{after: 15.0, max: 4.0e-3}]}
  - id: ellipse_headings
    description: "the 2 m × 1 m ellipse (heading rate 0.4-1.6 rad/s) from four initial heading errors, 48 V, the LMI's α auto for both laws, 12 s"
    sweep:
      base: ../scenarios/ellipse_ratio2.yaml
      exact: true
      set: {duration: 12.0, controller.fu2018.lmi.alpha: auto}
      axes: [{key: "initial_state.pose[2]", values: [-1.5707963267948966, -0.7853981633974483, 0.7853981633974483, 1.5707963267948966]}]
    laws: [fu2018, fu2018_bounded]
    labels: {"initial_state.pose[2]": "θ0 (rad): the heading error (the reference starts facing +y, θ = 0)"}
    short:
      axes: [{key: "initial_state.pose[2]", values: [1.5707963267948966]}]
  - id: large_error_wide
    description: "the large initial error over the reference's rate and the initial heading (circle r = 3 m about (4, −1), robot at the origin, 10 A, abort at 30 m), judged over t ≥ 15 s"
    sweep:
      base: ../scenarios/large_initial_error.yaml
      exact: true
      set: {expect.abort_error: 30.0, expect.max_error: [{after: 15.0, max: 4.0e-3}]}
      axes:
        - {key: reference.rate, values: [0.5, 1.0, 1.5]}
        - {key: "initial_state.pose[2]", values: [0.0, 1.5707963267948966, 3.141592653589793, -1.5707963267948966]}
    laws: [fu2018, fu2018_bounded]
    short:
      axes:
        - {key: reference.rate, values: [1.0]}
        - {key: "initial_state.pose[2]", values: [1.5707963267948966]}
  - id: large_error_vectorised
    description: "the shipped start (1 rad/s, θ0 = π/2) once more, with the laws' vectorised forms (a sweep's default), judged over t ≥ 15 s"
    sweep:
      base: ../scenarios/large_initial_error.yaml
      set: {expect.abort_error: 30.0, expect.max_error: [{after: 15.0, max: 4.0e-3}]}
      axes: [{key: "initial_state.pose[2]", values: [1.5707963267948966]}]
    laws: [fu2018, fu2018_bounded]
    prose: >-
      The other sweep blocks of this page set `exact: true`: every law through its scalar
      form, each row its single run (`nh-mj run`) bit for bit. A sweep's default
      vectorised forms differ from the scalar ones by ulps (docs/sweeps.md). From this
      start the paper's law asks kilovolts that the supply clips for most of the run, the
      loop does not contract, and those ulps decide the outcome: compare this block's
      fu2018 row with block large_error_late's (claims paper_law_late,
      paper_law_vectorised).
  - id: large_error_translated
    description: "the same at 1 rad/s translated: the circle about the origin, the robot at (−4, 1)"
    sweep:
      base: ../scenarios/large_initial_error.yaml
      exact: true
      set: {expect.abort_error: 30.0, expect.max_error: [{after: 15.0, max: 4.0e-3}],
            reference.center: [0.0, 0.0], "initial_state.pose[0]": -4.0,
            "initial_state.pose[1]": 1.0}
      axes:
        - {key: "initial_state.pose[2]", values: [0.0, 1.5707963267948966, 3.141592653589793, -1.5707963267948966]}
    laws: [fu2018, fu2018_bounded]
    short:
      axes: [{key: "initial_state.pose[2]", values: [1.5707963267948966]}]
  - id: large_error_world_origin
    description: "fu2018_bounded at 1 rad/s with its chained coordinates about the world origin instead of the reference's centroid"
    sweep:
      base: ../scenarios/large_initial_error.yaml
      exact: true
      set: {expect.abort_error: 30.0, expect.max_error: [{after: 15.0, max: 4.0e-3}],
            controller.fu2018_bounded.origin: [0.0, 0.0]}
      axes:
        - {key: "initial_state.pose[2]", values: [0.0, 1.5707963267948966, 3.141592653589793, -1.5707963267948966]}
    laws: [fu2018_bounded]
    short:
      axes: [{key: "initial_state.pose[2]", values: [1.5707963267948966]}]
  - id: large_error_ideal
    description: "fu2018_bounded at 1.5 rad/s (4.5 m/s on the 3 m circle) on the ideal plant: no wheel slip"
    compare: large_initial_error
    axes:
      - {key: "initial_state.pose[2]", values: [0.0, 1.5707963267948966, 3.141592653589793, -1.5707963267948966]}
    laws: [fu2018_bounded]
    set: {plant: ideal, reference.rate: 1.5, expect.abort_error: 30.0,
          expect.max_error: [{after: 15.0, max: 4.0e-3}]}
    short:
      axes: [{key: "initial_state.pose[2]", values: [1.5707963267948966]}]
  - id: design_48v
    description: "fu2018_bounded's bounds on the paper's circle at 48 V"
    probe: bounded_design
    scenario: fu2018_circle
    laws: [fu2018_bounded]
  - id: design_12v
    description: "the same at 12 V"
    probe: bounded_design
    scenario: fu2018_circle
    laws: [fu2018_bounded]
    set: {motors.supply: 12.0}
  - id: window_48v
    description: "the voltage window along the paper's circle at 48 V"
    probe: voltage_window
    scenario: fu2018_circle
    laws: [fu2018_bounded]
    set: {render.enabled: false}
  - id: window_12v
    description: "the voltage window at 12 V"
    probe: voltage_window
    scenario: fu2018_circle
    laws: [fu2018_bounded]
    set: {render.enabled: false, motors.supply: 12.0}
  - id: window_12v_8a
    description: "the voltage window at 12 V and 8 A (bounded_12v)"
    probe: voltage_window
    scenario: bounded_12v
    laws: [fu2018_bounded]
  - id: window_12v_8a_ideal
    description: "the same on the ideal plant"
    probe: voltage_window
    scenario: bounded_12v
    laws: [fu2018_bounded]
    set: {plant: ideal}
  - id: window_large_error
    description: "the voltage window from the large initial error (48 V, 10 A)"
    probe: voltage_window
    scenario: large_initial_error
    laws: [fu2018_bounded]
  # --------------------------------------------------------------- the adaptive law
  - id: ka_plus20
    description: "the law's Ka 20 % high (adaptive_ka_plus20), judged over the last 5 s"
    compare: adaptive_ka_plus20
    laws: [fu2018, fu2018_adaptive]
    set: {expect.max_error: [{after: 15.0, max: 2.0e-3}]}
  - id: ka_minus20
    description: "the law's Ka 20 % low (adaptive_ka_minus20), judged over the last 5 s"
    compare: adaptive_ka_minus20
    laws: [fu2018, fu2018_adaptive]
    set: {expect.max_error: [{after: 15.0, max: 2.0e-3}]}
  - id: estimates_ka_plus20
    description: "where K̂a and R̂ end, the law's Ka 20 % high"
    probe: adaptive_estimates
    scenario: adaptive_ka_plus20
    laws: [fu2018_adaptive]
  - id: estimates_ka_minus20
    description: "the same, Ka 20 % low"
    probe: adaptive_estimates
    scenario: adaptive_ka_minus20
    laws: [fu2018_adaptive]
  - id: estimates_r_plus30
    description: "the same, the law's R 30 % high (its Ka right)"
    probe: adaptive_estimates
    scenario: adaptive_ka_plus20
    laws: [fu2018_adaptive]
    set: {controller.model_mismatch.Ka: 1.0, controller.model_mismatch.R: 1.3}
  - id: ellipse_r_plus30
    description: "the 2.5 m × 2 m ellipse (ellipse), the law's R 30 % high, over fu2018_adaptive's γR, judged over the last 5 s"
    compare: ellipse
    axes: [{key: controller.fu2018_adaptive.gamma_R, values: [0.0, 0.01, 0.05, 0.5]}]
    labels: {controller.fu2018_adaptive.gamma_R: "γR (Ω²/J)"}
    laws: [fu2018, fu2018_adaptive]
    set: {controller.model_mismatch.R: 1.3, expect.max_error: [{after: 15.0, max: 5.0e-3}]}
    prose: >-
      fu2018 does not read γR: its rows repeat one run, the paper's law with the wrong R.
    short:
      axes: [{key: controller.fu2018_adaptive.gamma_R, values: [0.05]}]
  - id: ellipse_exact
    description: "the same ellipse with the exact model, judged over the last 5 s"
    compare: ellipse
    laws: [fu2018]
    set: {expect.max_error: [{after: 15.0, max: 5.0e-3}]}
claims:
  - id: supply_held_12v
    text: "at 12 V, fu2018_bounded applies |V| ≤ the supply at every step, by its own window (not the driver's clip)"
    source: ours
    criterion: {metric: peak_V_applied, runs: [circle_12v, bounded_12v], laws: [fu2018_bounded], op: "<=", threshold: 12.0}
  - id: window_is_not_the_clip
    text: "what fu2018_bounded asks at 12 V exceeds the supply: the window, part of the law, is what keeps it there"
    source: ours
    criterion: {metric: peak_V_asked, runs: [circle_12v, bounded_12v], laws: [fu2018_bounded], op: ">", threshold: 12.0}
  - id: converges_12v
    text: "at 12 V, fu2018_bounded's error stays below 1e-2 from t = 15 s on"
    source: ours
    criterion: {metric: settling_1e2, runs: [circle_12v, bounded_12v], laws: [fu2018_bounded], op: "<=", threshold: 15.0}
  - id: paper_law_12v
    text: "at 12 V, the paper's law (clipped by the supply) also has its error below 1e-2 from t = 15 s on"
    source: ours
    criterion: {metric: settling_1e2, runs: [circle_12v, bounded_12v], laws: [fu2018], op: "<=", threshold: 15.0}
  - id: unsaturated_same
    text: "where nothing saturates (48 V), fu2018_bounded is within 10 % of fu2018's error after 8 s"
    source: ours
    criterion: {metric: max_e, runs: [circle_48v], laws: [fu2018_bounded], against: fu2018, op: "<=", threshold: 1.1}
  - id: window_idle_48v
    text: "on the paper's circle at 48 V the window never acts"
    source: ours
    criterion: {metric: window_steps, runs: [window_48v], op: "<=", threshold: 0.0}
  - id: window_start_only
    text: "at 12 V the window acts only in the first second"
    source: ours
    criterion: {metric: last_s, runs: [window_12v, window_12v_8a], op: "<=", threshold: 1.0}
  - id: current_limit_8a
    text: "at 12 V and 8 A the measured current stays within the limit plus the window's one approximation (ω constant over a period)"
    source: ours
    criterion: {metric: peak_I, runs: [bounded_12v], laws: [fu2018_bounded], op: "<=", threshold: 8.001}
    prose: >-
      The window's bound on that approximation is (Ka/L)·max|ω̇|·Ts²/2:
      {claims.drift_ideal.value:.2g} A on the ideal plant (block window_12v_8a_ideal),
      larger on MuJoCo where the logged ω̇ carries the contacts' steps. The threshold,
      8.001 A, allows 1 mA.
  - id: drift_ideal
    text: "on the ideal plant that approximation moves the current by less than 10 mA"
    source: ours
    criterion: {metric: omega_drift_bound, runs: [window_12v_8a_ideal], op: "<", threshold: 0.01}
  - id: current_limit_10a
    text: "from the large initial error fu2018_bounded stays within the 10 A limit (plus 1 mA)"
    source: ours
    criterion: {metric: peak_I, runs: [large_error], laws: [fu2018_bounded], op: "<=", threshold: 10.001}
  - id: paper_law_current
    text: "the paper's law from the large initial error stays within the 10 A limit"
    source: ours
    criterion: {metric: peak_I, runs: [large_error, large_error_wide], laws: [fu2018], op: "<=", threshold: 10.001}
  - id: large_error_bounded
    text: "from the large initial error, fu2018_bounded is within 6e-3 after 8 s (the scenario's bound)"
    source: ours
    criterion: {metric: max_e, runs: [large_error], laws: [fu2018_bounded], op: "<=", threshold: 6.0e-3}
  - id: large_error_paper
    text: "from the large initial error, the paper's law is within 6e-3 after 8 s"
    source: ours
    criterion: {metric: max_e, runs: [large_error], laws: [fu2018], op: "<=", threshold: 6.0e-3}
  - id: paper_law_late
    text: "from the large initial error, the paper's law (single run) is within 4e-3 over t ≥ 15 s"
    source: ours
    criterion: {metric: max_e, runs: [large_error_late], laws: [fu2018], op: "<=", threshold: 4.0e-3}
  - id: paper_law_vectorised
    text: "from the same start, the paper's law in its vectorised form is within 4e-3 over t ≥ 15 s"
    source: ours
    criterion: {metric: max_e, runs: [large_error_vectorised], laws: [fu2018], op: "<=", threshold: 4.0e-3}
    prose: >-
      The same start, the same law, two evaluations that differ by ulps. Where these two
      verdicts differ, the outcome of this start is decided by the last bits: neither is
      the law's property, and a region-of-attraction map is uncertain at such starts.
  - id: bounded_vectorised
    text: "fu2018_bounded's outcome from that start does not depend on the form: within 4e-3 over t ≥ 15 s in both"
    source: ours
    criterion: {metric: max_e, runs: [large_error_late, large_error_vectorised], laws: [fu2018_bounded], op: "<=", threshold: 4.0e-3}
  - id: ellipse_bounded
    text: "on the ellipse fu2018_bounded is within 3e-3 after 8 s (the scenario's bound) from every initial heading error up to ±π/2"
    source: ours
    criterion: {metric: max_e, runs: [ellipse_headings], laws: [fu2018_bounded], op: "<=", threshold: 3.0e-3}
  - id: ellipse_paper
    text: "on the ellipse the paper's law (same design) is within 3e-3 after 8 s from every one of those headings"
    source: ours
    criterion: {metric: max_e, runs: [ellipse_headings], laws: [fu2018], op: "<=", threshold: 3.0e-3}
  - id: wide_bounded_1
    text: "at 1 rad/s fu2018_bounded converges (within 4e-3 over t ≥ 15 s) from every initial heading"
    source: ours
    criterion: {metric: max_e, runs: [large_error_wide], laws: [fu2018_bounded], where: {reference.rate: 1.0}, op: "<=", threshold: 4.0e-3}
  - id: wide_bounded_05
    text: "at 0.5 rad/s fu2018_bounded converges from every initial heading"
    source: ours
    criterion: {metric: max_e, runs: [large_error_wide], laws: [fu2018_bounded], where: {reference.rate: 0.5}, op: "<=", threshold: 4.0e-3}
  - id: wide_bounded_15
    text: "at 1.5 rad/s (4.5 m/s) fu2018_bounded converges from every initial heading on MuJoCo"
    source: ours
    criterion: {metric: max_e, runs: [large_error_wide], laws: [fu2018_bounded], where: {reference.rate: 1.5}, op: "<=", threshold: 4.0e-3}
    prose: >-
      On the ideal plant it converges from every heading at this rate (claim
      ideal_bounded_15): the wheels slip on MuJoCo. The law, like the paper's, assumes
      rolling without slip; the current limit bounds the longitudinal force, not the
      friction circle.
  - id: ideal_bounded_15
    text: "at 1.5 rad/s on the ideal plant fu2018_bounded converges from every initial heading"
    source: ours
    criterion: {metric: max_e, runs: [large_error_ideal], op: "<=", threshold: 4.0e-3}
  - id: wide_paper
    text: "the paper's law converges from every rate and initial heading of the large initial error"
    source: ours
    criterion: {metric: max_e, runs: [large_error_wide], laws: [fu2018], op: "<=", threshold: 4.0e-3}
  - id: translated_paper
    text: "the paper's law converges from every initial heading once the same task is translated to the world origin"
    source: ours
    criterion: {metric: max_e, runs: [large_error_translated], laws: [fu2018], op: "<=", threshold: 4.0e-3}
    prose: >-
      The chained coordinates, and with them the paper's law, depend on where the world
      origin is; the task does not. fu2018_bounded takes its chained coordinates about the
      reference's centroid; block large_error_world_origin is it about the world origin.
  - id: world_origin_bounded
    text: "fu2018_bounded about the world origin still converges from every initial heading at 1 rad/s"
    source: ours
    criterion: {metric: max_e, runs: [large_error_world_origin], op: "<=", threshold: 4.0e-3}
  - id: adaptive_tracks
    text: "with the law's Ka ±20 % off, fu2018_adaptive is within 2e-3 over the last 5 s"
    source: ours
    criterion: {metric: max_e, runs: [ka_plus20, ka_minus20], laws: [fu2018_adaptive], op: "<", threshold: 2.0e-3}
  - id: paper_law_ka
    text: "with the law's Ka ±20 % off, the paper's law is within 2e-3 over the last 5 s"
    source: ours
    criterion: {metric: max_e, runs: [ka_plus20, ka_minus20], laws: [fu2018], op: "<", threshold: 2.0e-3}
  - id: ka_identified
    text: "K̂a ends within 2 % of the true Ka"
    source: ours
    criterion: {metric: Ka_hat_error, runs: [estimates_ka_plus20, estimates_ka_minus20, estimates_r_plus30], op: "<=", threshold: 0.02}
  - id: r_not_identified
    text: "on the circle R is not identified: R̂ ends more than 5 % off the true R"
    source: ours
    criterion: {metric: R_hat_error, runs: [estimates_ka_plus20, estimates_ka_minus20, estimates_r_plus30], op: ">", threshold: 0.05}
    prose: >-
      At a steady speed the current tends to 0 (the model has no friction), so R̂'s
      regressor I vanishes: R is excited only by the transient, which moves R̂ in any
      direction the energy balance allows.
  - id: r_stops
    text: "R̂ stops where the transient left it: it moves by less than 1 µΩ over the last 10 s"
    source: ours
    criterion: {metric: R_hat_moved_late, runs: [estimates_ka_plus20, estimates_ka_minus20, estimates_r_plus30], op: "<", threshold: 1.0e-6}
  - id: r_adaptation_helps
    text: "on the ellipse with R 30 % high, adapting R at γR = 0.05 leaves less error than the paper's law"
    source: ours
    criterion: {metric: max_e, runs: [ellipse_r_plus30], laws: [fu2018_adaptive], where: {controller.fu2018_adaptive.gamma_R: 0.05}, against: fu2018, op: "<", threshold: 1.0}
figures:
  - id: ellipse_headings
    run: ellipse_headings
    metric: max_e
    claim: ellipse_bounded
    caption: "The ellipse: max |e| after 8 s against the initial heading error, both laws"
  - id: large_error_wide
    run: large_error_wide
    metric: max_e
    x: "initial_state.pose[2]"
    caption: "The large initial error: max |e| over t ≥ 15 s against the initial heading, per law and reference rate"
  - id: large_error_current
    run: large_error_wide
    metric: peak_I
    x: "initial_state.pose[2]"
    caption: "The large initial error: the peak current against the initial heading (the limit is 10 A)"
  - id: ellipse_gamma_r
    run: ellipse_r_plus30
    metric: max_e
    caption: "The ellipse with R 30 % high: max |e| over the last 5 s against γR"
    log: true
short:
  set: {duration: 1.0, expect.max_error: [{after: 0.5, max: 3.0e-3}]}
