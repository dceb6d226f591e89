# The paper's claims, measured: Fu, Tian, Chai, Jing, Li and Su, "Motion Tracking Control
# Design for a Class of Nonholonomic Mobile Robot Systems", IEEE TSMC 2018
# (shared/paper/fu2018-tsmc.txt). Its section IV scenario on both plants; (a) the
# electrical time constant L/R; (b) the control rate; (c) ±20 % model errors; (d) supply
# 12 V and 24 V; the inequality (49), the LMI (23), the structure (Properties 1-2,
# Assumption 3, (38)-(39)) and Remark 8 by probes (nh_mj/studies/probes.py).
# Favourable and unfavourable results side by side; docs/studies.md describes the format.
#   nh-mj study studies/paper_claims.yaml --out docs/studies/paper_claims --workers 2
#   nh-mj study studies/paper_claims.yaml --short        # CI: a few seconds of CPU
# The six shipped laws are named (not `all`): a law registered later is not a claim of
# this page until it is added here.
description: "The paper's claims, measured"
prose: >-
  The paper: Fu, Tian, Chai, Jing, Li and Su, "Motion Tracking Control Design for a Class
  of Nonholonomic Mobile Robot Systems", IEEE TSMC 2018 (text: shared/paper/fu2018-tsmc.txt).
  Its section IV scenario is `scenarios/fu2018_circle.yaml`: the circle
  qd = (2 cos t, 2 sin t, t) (m, m, rad), from q(0) = (3, 0, 0.5) at rest, with the
  paper's heading convention, θ = 0 facing +y (the paper's constants: radius 2 m, 1 rad/s,
  vd = (2, 1)). The paper gives no parameter values; the model's (with L/R, `tau_e`)
  are in the block `model` below. Errors are e = q − qd
  (m, m, rad); a run converges where `max_e`, the largest max_i |e_i| after the
  scenario's expect time, is within the scenario's own bound, 3 mm after 8 s, unless a
  claim states another. `peak_V_asked` is what the law asks, before the supply clips it;
  `clipped_s` how long the supply (or the law's own bound) clipped it. A run that stopped
  early has the status `diverged` in its row; a run that completed far off the circle
  has the status `completed` and a large `max_e`: the page says "diverged" only of the
  first. Every claim below is judged by its criterion (metric, rows, threshold, verdict
  rule); the rows that did not pass are listed under it.
  Not tested here: the abstract's "reduce computational burden" against [21] (the law
  of [21] is not implemented, so there is nothing to compare the cost with); §I's
  "high-velocity movement and highly varying loads" (no such scenario in this study);
  and any attribution of fu2018_torque's gap at small L/R to (48)'s cross term
  −KNᵀB2ᵀR2ε (no shipped law removes that term alone, so the attribution is not made).
  Beyond the paper: docs/beyond-the-paper.md (the bounded and adaptive laws, the region
  of attraction) and docs/studies/cross_law/study.md (every law over the initial
  heading, the supply, a far start and a Ka error).
metrics: [max_e, rms_e, settling_1e3, peak_V_asked, clipped_s, peak_I]
runs:
  - id: model
    description: the model's parameters, supply and control rate (the paper gives none)
    probe: model_parameters
    scenario: fu2018_circle
    laws: [fu2018]
    set: {plant: ideal, render.enabled: false, outputs.plots: false}
  - id: supply
    description: "section IV and (d): the paper's scenario, 20 s, on both plants at 12, 24 and 48 V (48 V: the model's)"
    compare: fu2018_circle
    axes:
      - {key: plant, values: [ideal, mujoco]}
      - {key: motors.supply, values: [12.0, 24.0, 48.0]}
    labels: {plant: plant, motors.supply: "supply (V)"}
    laws: [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque, jiang_nijmeijer, kanayama]
    set: {render.enabled: false, outputs.plots: false, expect.max_voltage: null}
    short:
      axes:
        - {key: plant, values: [ideal]}
        - {key: motors.supply, values: [12.0, 48.0]}
    prose: >-
      The ideal plant integrates the paper's (50)–(52) (scipy DOP853, rtol 1e-10, between
      control instants); MuJoCo adds the wheels' soft contacts, whose sideways creep on a
      turn leaves a floor of about a millimetre (models/diffdrive/README.md). The paper's
      law has no notion of a voltage limit: (48) asks what it needs, and a clipped start
      is outside its proof.
  - id: structure
    description: "fu2018 on the ideal plant, the paper's scenario: Property 1, Assumption 3, (38)–(39) and the error's decay"
    probe: structure
    scenario: fu2018_circle
    laws: [fu2018]
    set: {plant: ideal, render.enabled: false, outputs.plots: false}
    prose: >-
      Property 2 (Ḋ3 − 2R2ᵀC2 skew-symmetric) is not measured: for this robot C = 0 and
      C2 = D Ṙ2, so Ḋ3 − 2R2ᵀC2 = Ṙ2ᵀDR2 − R2ᵀDṘ2, skew-symmetric for every state by
      algebra; a finite-difference check along a run would measure only the difference
      scheme's error. Likewise det R2ᵀR2 = det Φ1ᵀΦ1 = 1 for every state (R(q)ᵀR(q) = I),
      so its measured range only confirms the recomputation.
  - id: lyapunov
    description: "(49) along fu2018's run on the ideal plant, the paper's scenario, at 1 kHz"
    probe: lyapunov_49
    scenario: fu2018_circle
    laws: [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque]
    set: {plant: ideal, render.enabled: false, outputs.plots: false}
    prose: >-
      Vf = V3 + V4 + V6 (45) and ζ = I − I* are the law's own diagnostics at each control
      instant, Λ its Λ = current_bandwidth · L. The law is sampled with a zero-order
      hold, so (49), derived for the continuous-time law, is evaluated on each control
      interval as its mean: ΔVf/Δt against the trapezoid mean of −ζᵀΛζ. Intervals that
      start with Vf below 1e-12 of Vf(0) are left out: there the integrator's error, not
      the law, decides the sign (nh_mj/studies/probes.py, VF_FLOOR, derives the floor).
      Laws that log no Vf of (45) are refused rows.
  - id: lyapunov_20hz
    description: "(49) along fu2018's run on the ideal plant, the paper's scenario, sampled at 20 Hz"
    probe: lyapunov_49
    scenario: fu2018_circle
    laws: [fu2018]
    set: {plant: ideal, render.enabled: false, outputs.plots: false, controller.rate: 20.0}
  - id: lmi
    description: the LMI (23) design fu2018 builds for the paper's scenario
    probe: lmi_design
    scenario: fu2018_circle
    laws: [fu2018]
    set: {plant: ideal, render.enabled: false, outputs.plots: false}
  - id: derivatives
    description: "Remark 8: which level of fu2018 moves when u̇d or üd is shifted by 0.1"
    probe: derivative_order
    scenario: fu2018_circle
    laws: [fu2018, fu2018_torque]
    set: {plant: ideal, render.enabled: false, outputs.plots: false}
    prose: >-
      The paper's Stage I is "the controllers at kinematic and dynamic level" (§I), that
      is u* (20), (24) and I* (39); Stage II is the actuator level, V (48). A level that
      does not read a derivative moves by exactly 0 when it is shifted.
  - id: a_circle
    description: "(a) L/R from 0.1 ms to 200 ms in eleven steps (R = 1 Ω), the ideal plant, no supply limit: fu2018 with Λ = R (current_bandwidth = R/L) and fu2018_torque"
    compare: fu2018_circle
    # current_bandwidth = R/L with the model's R = 1 Ω (the block `model`): Λ = R, the
    # choice that makes −Λζ + R I = R I* (docs/theory.md §6). The point beyond 50 ms
    # extends the 0.1-50 ms range asked for, to find where the torque-level design fails.
    axes:
      - {key: motors.L, values: [1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1, 2.0e-1]}
      - {key: controller.fu2018.current_bandwidth, values: [1.0e+4, 5.0e+3, 2.0e+3, 1.0e+3, 5.0e+2, 2.0e+2, 1.0e+2, 5.0e+1, 2.0e+1, 1.0e+1, 5.0]}
    combine: zip
    labels: {motors.L: "L (H)", controller.fu2018.current_bandwidth: "fu2018's current_bandwidth (rad/s)"}
    laws: [fu2018, fu2018_torque]
    set: {plant: ideal, duration: 12.0, render.enabled: false, outputs.plots: false, motors.supply: 1.0e+4,
          expect.max_voltage: null}
    short:
      axes:
        - {key: motors.L, values: [5.0e-2]}
        - {key: controller.fu2018.current_bandwidth, values: [2.0e+1]}
    prose: >-
      fu2018_torque is Fu et al.'s kinematic and dynamic levels with the static inversion
      V = R I* + Ka ω (no L İ*, no current loop); it ignores fu2018's current_bandwidth.
      The supply (1e4 V) is set so high that no ask is clipped: the laws' asks are
      compared, not a clipping.
  - id: a_default
    description: "(a) the same L/R range, fu2018 with the default current_bandwidth (Λ = 200 rad/s · L)"
    compare: fu2018_circle
    axes:
      - {key: motors.L, values: [1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1, 2.0e-1]}
    labels: {motors.L: "L (H)"}
    laws: [fu2018]
    set: {plant: ideal, duration: 12.0, render.enabled: false, outputs.plots: false, motors.supply: 1.0e+4,
          expect.max_voltage: null}
    short:
      axes: [{key: motors.L, values: [5.0e-2]}]
  - id: a_ellipse
    description: "(a) on the ellipse (heading rate 0.8–1.25 rad/s, so I* keeps changing), 15 s, judged after 10 s: fu2018 with Λ = R and fu2018_torque"
    compare: ellipse
    axes:
      - {key: motors.L, values: [1.0e-4, 2.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2, 2.0e-2, 5.0e-2, 1.0e-1, 2.0e-1]}
      - {key: controller.fu2018.current_bandwidth, values: [1.0e+4, 5.0e+3, 2.0e+3, 1.0e+3, 5.0e+2, 2.0e+2, 1.0e+2, 5.0e+1, 2.0e+1, 1.0e+1, 5.0]}
    combine: zip
    labels: {motors.L: "L (H)", controller.fu2018.current_bandwidth: "fu2018's current_bandwidth (rad/s)"}
    laws: [fu2018, fu2018_torque]
    set: {plant: ideal, duration: 15.0, render.enabled: false, outputs.plots: false, motors.supply: 1.0e+4,
          expect.max_voltage: null, "expect.max_error": [{after: 10.0, max: 5.0e-3}]}
    short:
      axes:
        - {key: motors.L, values: [5.0e-2]}
        - {key: controller.fu2018.current_bandwidth, values: [2.0e+1]}
  - id: b_rate
    description: "(b) the control rate from 1000 Hz down to 20 Hz (zero-order hold), the ideal plant, 12 s"
    compare: fu2018_circle
    axes:
      - {key: controller.rate, values: [1000.0, 500.0, 200.0, 100.0, 50.0, 20.0]}
    labels: {controller.rate: "control rate (Hz)"}
    laws: [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque, jiang_nijmeijer, kanayama]
    set: {plant: ideal, duration: 12.0, render.enabled: false, outputs.plots: false, expect.max_voltage: null}
    short:
      axes: [{key: controller.rate, values: [20.0]}]
    prose: >-
      physics.timestep, 1 ms, divides every control period here. fu2018's sampled current
      loop is stable only for Λ < 2R/(1 − e^(−R Ts/L)) (docs/theory.md §6): a law that
      refuses a rate is a `refused` row with the bound in its message.
  - id: c_mismatch
    description: "(c) the controller's model off by ×0.8 or ×1.2 in Ka, R, KN, m or I0 (the plant exact), the ideal plant, 15 s, judged after 10 s"
    compare: fu2018_circle
    axes:
      - {key: controller.model_mismatch.Ka, values: [1.0, 0.8, 1.2, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]}
      - {key: controller.model_mismatch.R,  values: [1.0, 1.0, 1.0, 0.8, 1.2, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]}
      - {key: controller.model_mismatch.KN, values: [1.0, 1.0, 1.0, 1.0, 1.0, 0.8, 1.2, 1.0, 1.0, 1.0, 1.0]}
      - {key: controller.model_mismatch.m,  values: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.8, 1.2, 1.0, 1.0]}
      - {key: controller.model_mismatch.I0, values: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.8, 1.2]}
    combine: zip
    labels: {controller.model_mismatch.Ka: "Ka ×", controller.model_mismatch.R: "R ×",
             controller.model_mismatch.KN: "KN ×", controller.model_mismatch.m: "m ×",
             controller.model_mismatch.I0: "I0 ×"}
    laws: [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque, jiang_nijmeijer, kanayama]
    set: {plant: ideal, duration: 15.0, render.enabled: false, outputs.plots: false, expect.max_voltage: null,
          "expect.max_error": [{after: 10.0, max: 3.0e-3}]}
    short:
      axes:
        - {key: controller.model_mismatch.Ka, values: [1.2]}
        - {key: controller.model_mismatch.R,  values: [1.0]}
        - {key: controller.model_mismatch.KN, values: [1.0]}
        - {key: controller.model_mismatch.m, values: [1.0]}
        - {key: controller.model_mismatch.I0, values: [1.0]}
    prose: >-
      The first point is the nominal model. The paper assumes the model exact (L, R, Ka,
      KN, m, I0 all appear in (39) and (48)) and claims no robustness: these claims are
      ours.
claims:
  # Section IV
  - id: sec4_ideal
    text: "the controller makes the robot track the circle from q(0) = (3, 0, 0.5) (θ = 0 faces +y), q̇(0) = 0, on the ideal plant"
    source: {paper: "§IV, Figs. 2–4 (\"verified the control method\")"}
    criterion: {metric: max_e, runs: [supply], laws: [fu2018], where: {plant: ideal, motors.supply: 48.0},
                op: "<=", threshold: 3.0e-3}
  - id: sec4_mujoco
    text: "the same on MuJoCo (contact wheels): within the scenario's 3 mm after 8 s"
    source: {paper: "§IV, Figs. 2–4"}
    criterion: {metric: max_e, runs: [supply], laws: [fu2018], where: {plant: mujoco, motors.supply: 48.0},
                op: "<=", threshold: 3.0e-3}
  - id: sec4_voltage
    text: "the paper's law asks at most the scenario's 20 V (its expect.max_voltage) on the paper's scenario"
    source: ours
    criterion: {metric: peak_V_asked, runs: [supply], laws: [fu2018], where: {motors.supply: 48.0},
                op: "<=", threshold: 20.0}
  - id: asymptotic
    text: "the error decays exponentially (a positive fitted decay rate of max_i |e_i|, 1/s), on the ideal plant"
    source: {paper: "§V; Remarks 5–6 (V3 = V1 + δV2 exponentially stable)"}
    criterion: {metric: decay_rate, runs: [structure], laws: [fu2018], op: ">", threshold: 0.0}
    prose: >-
      Decay rate {claims.asymptotic.value:.3g} 1/s. Shown from the paper's initial state
      only, not globally (the region: docs/beyond-the-paper.md, docs/studies/cross_law/study.md).
  - id: asymptotic_floor
    text: "the error reaches the integrator's floor: max_i |e_i| over the last 5 s ≤ 1e-9 (3 × rtol 1e-10 × |q| ≈ 3 m), on the ideal plant"
    source: {paper: "§V (asymptotic tracking)"}
    criterion: {metric: tail_max_e, runs: [structure], laws: [fu2018], op: "<=", threshold: 1.0e-9}
  # (49)
  - id: eq49
    text: "V̇f < −ζᵀΛζ along the closed loop of (48), evaluated interval by interval along the logged states (margin < 0 W), at 1 kHz"
    source: {paper: "§III-C, (45)–(49)"}
    criterion: {metric: margin_max, runs: [lyapunov], laws: [fu2018], op: "<", threshold: 0.0}
    prose: >-
      The worst margin, ΔVf/Δt + ⟨ζᵀΛζ⟩, is {claims.eq49.value:.3g} W; relative to
      |ΔVf/Δt| + ⟨ζᵀΛζ⟩ it is at worst {claims.eq49_rel.value:.3g} (−1 would be ζ = 0
      throughout; 0 the inequality's edge). The rows of the other Fu laws, in the block,
      are not the paper's law.
  - id: eq49_rel
    text: "(49) with a relative margin: (ΔVf/Δt + ⟨ζᵀΛζ⟩) / (|ΔVf/Δt| + ⟨ζᵀΛζ⟩) < 0 on every interval, at 1 kHz"
    source: {paper: "§III-C, (49)"}
    criterion: {metric: margin_rel_max, runs: [lyapunov], laws: [fu2018], op: "<", threshold: 0.0}
  - id: eq49_20hz
    text: "(49) still holds interval by interval when the law is sampled at 20 Hz (the paper's design is continuous-time)"
    source: ours
    criterion: {metric: margin_max, runs: [lyapunov_20hz], laws: [fu2018], op: "<", threshold: 0.0}
    prose: >-
      Fraction of the 20 Hz intervals where (49) fails: {claims.eq49_20hz_fraction.value:.3g}.
  - id: eq49_20hz_fraction
    text: "at 20 Hz, (49) fails on no interval (violated fraction ≤ 0)"
    source: ours
    criterion: {metric: violated_fraction, runs: [lyapunov_20hz], laws: [fu2018], op: "<=", threshold: 0.0}
  # the LMI
  - id: lmi_condition2
    text: "the LMI (23) gives K with condition 2: ‖F(sI − A − BK)⁻¹E‖∞ ≤ 1"
    source: {paper: "§III-B, (21)–(23), Remark 2"}
    criterion: {metric: hinf_norm, runs: [lmi], laws: [fu2018], op: "<=", threshold: 1.0}
  - id: lmi_stable
    text: "A + BK is stable (the largest real part of its eigenvalues < 0, 1/s)"
    source: {paper: "§III-B, (21)–(23)"}
    criterion: {metric: max_re_eig, runs: [lmi], laws: [fu2018], op: "<", threshold: 0.0}
  - id: lmi_feasible
    text: "the LMI (22) is feasible (its largest eigenvalue < 0), so (21) is quadratically stable, V̇1 < −α1‖Y‖²"
    source: {paper: "§III-B, (22), Remark 2"}
    criterion: {metric: max_eig_22, runs: [lmi], laws: [fu2018], op: "<", threshold: 0.0}
  # structure
  - id: property1
    text: "Property 1: D3 = R2ᵀ D R2 is positive definite along the run (smallest eigenvalue > 0)"
    source: {paper: "§III-B, Property 1"}
    criterion: {metric: d3_min_eig, runs: [structure], laws: [fu2018], op: ">", threshold: 0.0}
  - id: assumption3
    text: "Assumption 3: det R2ᵀR2 ≠ 0 along the run (its smallest value > 0)"
    source: {paper: "§III-B, Assumption 3"}
    criterion: {metric: det_r2tr2_min, runs: [structure], laws: [fu2018], op: ">", threshold: 0.0}
  - id: remark7
    text: "R2ᵀ B2 KN is invertible along the run, so I* (39) exists (smallest |det| > 0)"
    source: {paper: "Remark 7, (38)–(39)"}
    criterion: {metric: det_m_min, runs: [structure], laws: [fu2018], op: ">", threshold: 0.0}
  # Remark 8
  - id: remark8_kinematic
    text: "Stage I's kinematic level, u* (20), (24), needs no derivative of ud: u̇d shifted by 0.1 moves u* by exactly 0"
    source: {paper: "Remark 8; §I"}
    criterion: {metric: du_star_ud_dot, runs: [derivatives], laws: [fu2018], op: "<=", threshold: 0.0}
  - id: remark8_dynamic
    text: "Stage I's dynamic level, I* (39), needs no derivative of ud either (Remark 8 is of Stage I, both levels): u̇d shifted by 0.1 moves I* by exactly 0"
    source: {paper: "Remark 8; §I (\"Stage one is to design the controllers at kinematic and dynamic level\")"}
    criterion: {metric: dI_star_ud_dot, runs: [derivatives], laws: [fu2018], op: "<=", threshold: 0.0}
    prose: >-
      I* moves by {claims.remark8_dynamic.value:.3g} A when u̇d is shifted by 0.1: the
      dynamic level reads u̇d (the D2 R2 u̇ term of (33)–(39)), so Remark 8 fails for the
      Stage I the paper defines; it holds for the kinematic level alone
      (remark8_kinematic). Stage II reads üd through İ* (the block `derivatives`).
  # (a) L/R
  - id: a_ahead_circle
    text: "the actuator-level law is ahead of the torque-level design at every L/R on the circle: fu2018_torque's max_e / fu2018's (Λ = R) > 1"
    source: {paper: "§I; §III-C; §V (actuator dynamics play an important role)"}
    criterion: {metric: max_e, runs: [a_circle], laws: [fu2018_torque], against: fu2018, op: ">", threshold: 1.0}
    prose: >-
      The smallest ratio is {claims.a_ahead_circle.value:.3g}. The ratio is already large
      at the smallest L/R, where the inductance cannot matter: this page does not say
      which term of (48) makes it (the study's introduction says why).
  - id: a_ahead_ellipse
    text: "the same on the ellipse, where I* keeps changing: fu2018_torque's max_e / fu2018's > 1 at every L/R"
    source: {paper: "§I; §III-C"}
    criterion: {metric: max_e, runs: [a_ellipse], laws: [fu2018_torque], against: fu2018, op: ">", threshold: 1.0}
    prose: "The smallest ratio is {claims.a_ahead_ellipse.value:.3g}."
  - id: a_torque_circle
    text: "fu2018_torque tracks the circle within 3 mm after 8 s at every L/R up to 200 ms"
    source: ours
    criterion: {metric: max_e, runs: [a_circle], laws: [fu2018_torque], op: "<=", threshold: 3.0e-3}
  - id: a_torque_ellipse
    text: "fu2018_torque tracks the ellipse within its 5 mm after 10 s at every L/R up to 200 ms"
    source: ours
    criterion: {metric: max_e, runs: [a_ellipse], laws: [fu2018_torque], op: "<=", threshold: 5.0e-3}
  - id: a_fu2018_circle
    text: "fu2018 with Λ = R tracks the circle within 3 mm after 8 s at every L/R up to 200 ms"
    source: ours
    criterion: {metric: max_e, runs: [a_circle], laws: [fu2018], op: "<=", threshold: 3.0e-3}
  - id: a_fu2018_ellipse
    text: "fu2018 with Λ = R tracks the ellipse within its 5 mm after 10 s at every L/R up to 200 ms"
    source: ours
    criterion: {metric: max_e, runs: [a_ellipse], laws: [fu2018], op: "<=", threshold: 5.0e-3}
  - id: a_default_voltage
    text: "with the default current_bandwidth (Λ = 200 rad/s · L) fu2018 asks at most the model's 48 V at every L/R"
    source: ours
    criterion: {metric: peak_V_asked, runs: [a_default], laws: [fu2018], op: "<=", threshold: 48.0}
    prose: >-
      Its largest ask is {claims.a_default_voltage.value:.3g} V: Λ and L İ* both grow
      with L; Λ = R (a_circle) keeps the asks near the nominal case's.
  # (b) the rate
  - id: b_every_rate
    text: "every law tracks the circle within 3 mm after 8 s at every rate down to 20 Hz"
    source: {paper: "§III, §IV: the design is continuous-time; no rate is named (not claimed)"}
    criterion: {metric: max_e, runs: [b_rate], op: "<=", threshold: 3.0e-3}
    prose: "The worst max_e is {claims.b_every_rate.value:.3g} (m or rad)."
  # (c) model errors
  - id: c_fu2018
    text: "the paper's law keeps 3 mm after 10 s with Ka, R, KN, m or I0 off by ±20 %"
    source: {paper: "§II–III: the parameters are known (no robustness is claimed)"}
    criterion: {metric: max_e, runs: [c_mismatch], laws: [fu2018], op: "<=", threshold: 3.0e-3}
    prose: >-
      Ka ω is a feed-forward in (48) and nothing integrates its error away: a wrong Ka
      leaves a steady error (the rows below).
  - id: c_adaptive
    text: "fu2018_adaptive keeps 3 mm after 10 s with Ka, R, KN, m or I0 off by ±20 %"
    source: ours
    criterion: {metric: max_e, runs: [c_mismatch], laws: [fu2018_adaptive], op: "<=", threshold: 3.0e-3}
  - id: c_torque
    text: "fu2018_torque keeps 3 mm after 10 s with Ka, R, KN, m or I0 off by ±20 %"
    source: ours
    criterion: {metric: max_e, runs: [c_mismatch], laws: [fu2018_torque], op: "<=", threshold: 3.0e-3}
  - id: c_pi
    text: "the laws with a PI speed loop (kanayama, jiang_nijmeijer) keep 3 mm after 10 s with Ka, R, KN, m or I0 off by ±20 %"
    source: ours
    criterion: {metric: max_e, runs: [c_mismatch], laws: [jiang_nijmeijer, kanayama], op: "<=", threshold: 3.0e-3}
  # (d) the supply
  - id: d24_all
    text: "every law tracks the paper's circle at 24 V on both plants (3 mm after 8 s)"
    source: {paper: "§III-C, §IV: no voltage limit appears (not claimed)"}
    criterion: {metric: max_e, runs: [supply], where: {motors.supply: 24.0}, op: "<=", threshold: 3.0e-3}
  - id: d24_unclipped
    text: "at 24 V the supply never clips the four Fu laws (clipped_s ≤ 0 s) on either plant"
    source: ours
    criterion: {metric: clipped_s, runs: [supply], laws: [fu2018, fu2018_adaptive, fu2018_bounded, fu2018_torque],
                where: {motors.supply: 24.0}, op: "<=", threshold: 0.0}
    prose: >-
      The PI-loop laws ask over 48 V at the start (peak_V_asked in the table) and are
      clipped briefly at 24 V, yet track.
  - id: d12_bounded
    text: "fu2018_bounded (beyond the paper) tracks the circle at 12 V on both plants"
    source: ours
    criterion: {metric: max_e, runs: [supply], laws: [fu2018_bounded], where: {motors.supply: 12.0},
                op: "<=", threshold: 3.0e-3}
  - id: d12_lost
    text: "the paper's law and the other four laws lose the circle at 12 V on both plants (no row within 3 mm after 8 s)"
    source: ours
    verdict: none
    criterion: {metric: max_e, runs: [supply], laws: [fu2018, fu2018_adaptive, fu2018_torque, jiang_nijmeijer, kanayama],
                where: {motors.supply: 12.0}, op: "<=", threshold: 3.0e-3}
    prose: >-
      These runs complete (their status), far off the circle: they do not diverge. The
      next claim says where the supply clips them.
  - id: d12_clipped
    text: "where those laws lose the circle at 12 V, the supply clips them for at least half of the 20 s run (clipped_s ≥ 10 s)"
    source: ours
    criterion: {metric: clipped_s, runs: [supply], laws: [fu2018, fu2018_adaptive, fu2018_torque, jiang_nijmeijer, kanayama],
                where: {motors.supply: 12.0}, op: ">=", threshold: 10.0}
    prose: >-
      The least clipped of them is clipped for {claims.d12_clipped.value:.3g} s; they ask
      up to hundreds of volts (peak_V_asked in the block `supply`).
short:
  # 1 s runs judged after 0.5 s, one or two points per block: a smoke run of every
  # block and every claim (its verdicts are not the study's)
  set: {duration: 1.0, "expect.max_error": [{after: 0.5, max: 3.0e-3}]}
  laws: [fu2018, fu2018_torque]
figures:
  - id: supply
    run: supply
    metric: max_e
    x: motors.supply
    caption: "Section IV and (d): max |e| after 8 s against the supply, each law on each plant"
  - id: a_circle
    run: a_circle
    metric: max_e
    x: motors.L
    log_x: true
    claim: a_fu2018_circle
    caption: "(a) max |e| after 8 s against L (R = 1 Ω, so L/R in s), fu2018 with Λ = R and fu2018_torque"
  - id: a_ellipse
    run: a_ellipse
    metric: max_e
    x: motors.L
    log_x: true
    claim: a_fu2018_ellipse
    caption: "(a) the same on the ellipse, judged after 10 s"
  - id: a_default_voltage
    run: a_default
    metric: peak_V_asked
    log_x: true
    claim: a_default_voltage
    caption: "(a) the peak ask of fu2018 with its default current_bandwidth against L"
  - id: b_rate
    run: b_rate
    metric: max_e
    log_x: true
    claim: b_every_rate
    caption: "(b) max |e| after 8 s against the control rate, every law"
