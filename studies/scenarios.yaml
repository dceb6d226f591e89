# Every shipped scenario (scenarios/*.yaml) with its own law, judged by its own first
# expect.max_error bound: the numbers the README's scenario table used to type by hand.
# docs/studies.md describes the format.
#   nh-mj study studies/scenarios.yaml --out docs/studies/scenarios   # about 10 min of CPU
#   nh-mj study studies/scenarios.yaml --short                        # CI
description: "Every shipped scenario with its own law, judged by its own bound"
prose: >-
  Each shipped scenario runs as `nh-mj run` runs it (without video), with the law it
  names. max_e is the largest max_i |e_i| (m or rad; θ = 0 faces +y) over t >= the
  scenario's expect time, its first `expect.max_error` bound's start; the claim of each
  scenario is that bound. tests/test_scenarios.py asserts every bound of every scenario
  on each change; this page records the measured values.
metrics: [max_e, rms_e, settling_1e3, peak_V_asked, peak_V_applied, clipped_s, peak_I]
runs:
  - id: adaptive_ka_minus20
    description: "Paper's circle, controller Ka -20 %, adaptive Ka/R: no steady error"
    compare: adaptive_ka_minus20
    laws: [fu2018_adaptive]
    set: {render.enabled: false}
  - id: adaptive_ka_plus20
    description: "Paper's circle, controller Ka +20 %, adaptive Ka/R: no steady error"
    compare: adaptive_ka_plus20
    laws: [fu2018_adaptive]
    set: {render.enabled: false}
  - id: bounded_12v
    description: "Paper's circle at 12 V / 8 A with the saturation-aware law: converges"
    compare: bounded_12v
    laws: [fu2018_bounded]
    set: {render.enabled: false}
  - id: ellipse
    description: "Ellipse 2.5 m x 2 m, time-varying heading rate 0.8-1.25 rad/s"
    compare: ellipse
    laws: [fu2018]
    set: {render.enabled: false}
  - id: ellipse_ratio2
    description: "Ellipse 2 m x 1 m (heading rate 0.4-1.6 rad/s), π/2 heading error, bounded law"
    compare: ellipse_ratio2
    laws: [fu2018_bounded]
    set: {render.enabled: false}
  - id: fu2018_circle
    description: "Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)"
    compare: fu2018_circle
    laws: [fu2018]
    set: {render.enabled: false}
  - id: large_initial_error
    description: "7 m / π/2 initial error, circle about (4, -1), 10 A: the bounded law converges"
    compare: large_initial_error
    laws: [fu2018_bounded]
    set: {render.enabled: false}
  - id: low_friction
    description: "Paper's circle on a slippery floor (wheel friction 0.5): wheel spin, recovery"
    compare: low_friction
    laws: [fu2018]
    set: {render.enabled: false}
  - id: model_mismatch
    description: "Paper's circle, controller model 20% off in m (+) and I0 (-)"
    compare: model_mismatch
    laws: [fu2018]
    set: {render.enabled: false}
  - id: payload_step
    description: "Ellipse, unannounced 3 kg payload 0.1 m ahead of O at t = 6 s"
    compare: payload_step
    laws: [fu2018]
    set: {render.enabled: false}
    short: {set: {disturbances: []}}  # its payload drops at 6 s, after the short run
  - id: realistic_estimated
    description: "Realistic robot, every realism element on, its pose estimated (odometry, gyro, 10 Hz fixes)"
    compare: realistic_estimated
    laws: [fu2018]
    set: {render.enabled: false}
  - id: realistic_full
    description: "Realistic robot (Pololu 37D 50:1, DRV8874, 3S LiPo): every realism element on"
    compare: realistic_full
    laws: [fu2018]
    set: {render.enabled: false}
  - id: realistic_full_bounded
    description: "Realistic robot, every realism element on, saturation-aware law fu2018_bounded"
    compare: realistic_full_bounded
    laws: [fu2018_bounded]
    set: {render.enabled: false}
  - id: realistic_motors
    description: "Realistic robot (Pololu 37D 50:1 gearmotors, data sheet): real motors, ideal sensing"
    compare: realistic_motors
    laws: [fu2018]
    set: {render.enabled: false}
  - id: sensor_noise
    description: "Paper's circle, noisy pose/encoder/current measurements (seeded)"
    compare: sensor_noise
    laws: [fu2018]
    set: {render.enabled: false}
  - id: supply_12v
    description: "12 V supply with a 3:1 gear: clipped start, then tracks within the limit"
    compare: supply_12v
    laws: [fu2018]
    set: {render.enabled: false}
  - id: tabulated_ud
    description: "Tabulated ud(t): the r = 2 m circle at a rate varying 0.7-1.3 rad/s"
    compare: tabulated_ud
    laws: [fu2018]
    set: {render.enabled: false}
  - id: trailer2_line_ideal
    description: "Robot towing two trailers, ideal plant: chained straight line at 1 m/s"
    compare: trailer2_line_ideal
    laws: [fu2018_trailer]
    set: {render.enabled: false}
  - id: trailer_sine
    description: "Robot towing a trailer: chained sine at 0.6 m/s, from 0.33 m aside at rest"
    compare: trailer_sine
    laws: [fu2018_trailer]
    set: {render.enabled: false}
  - id: unmodelled_friction
    description: "Paper's circle with unmodelled wheel-bearing damping (steady error)"
    compare: unmodelled_friction
    laws: [fu2018]
    set: {render.enabled: false}
claims:
  - {id: adaptive_ka_minus20, text: "adaptive_ka_minus20: fu2018_adaptive meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [adaptive_ka_minus20], laws: [fu2018_adaptive], op: "<=", threshold: 0.003}}
  - {id: adaptive_ka_plus20, text: "adaptive_ka_plus20: fu2018_adaptive meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [adaptive_ka_plus20], laws: [fu2018_adaptive], op: "<=", threshold: 0.003}}
  - {id: bounded_12v, text: "bounded_12v: fu2018_bounded meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [bounded_12v], laws: [fu2018_bounded], op: "<=", threshold: 0.003}}
  - {id: ellipse, text: "ellipse: fu2018 meets the scenario's bound, max |e| <= 0.005 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [ellipse], laws: [fu2018], op: "<=", threshold: 0.005}}
  - {id: ellipse_ratio2, text: "ellipse_ratio2: fu2018_bounded meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [ellipse_ratio2], laws: [fu2018_bounded], op: "<=", threshold: 0.003}}
  - {id: fu2018_circle, text: "fu2018_circle: fu2018 meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [fu2018_circle], laws: [fu2018], op: "<=", threshold: 0.003}}
  - {id: large_initial_error, text: "large_initial_error: fu2018_bounded meets the scenario's bound, max |e| <= 0.006 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [large_initial_error], laws: [fu2018_bounded], op: "<=", threshold: 0.006}}
  - {id: low_friction, text: "low_friction: fu2018 meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [low_friction], laws: [fu2018], op: "<=", threshold: 0.003}}
  - {id: model_mismatch, text: "model_mismatch: fu2018 meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [model_mismatch], laws: [fu2018], op: "<=", threshold: 0.003}}
  - {id: payload_step, text: "payload_step: fu2018 meets the scenario's bound, max |e| <= 0.25 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [payload_step], laws: [fu2018], op: "<=", threshold: 0.25}}
  - {id: realistic_estimated, text: "realistic_estimated: fu2018 meets the scenario's bound, max |e| <= 0.03 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [realistic_estimated], laws: [fu2018], op: "<=", threshold: 0.03}}
  - {id: realistic_full, text: "realistic_full: fu2018 meets the scenario's bound, max |e| <= 0.0074 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [realistic_full], laws: [fu2018], op: "<=", threshold: 0.0074}}
  - {id: realistic_full_bounded, text: "realistic_full_bounded: fu2018_bounded meets the scenario's bound, max |e| <= 0.0075 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [realistic_full_bounded], laws: [fu2018_bounded], op: "<=", threshold: 0.0075}}
  - {id: realistic_motors, text: "realistic_motors: fu2018 meets the scenario's bound, max |e| <= 0.0052 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [realistic_motors], laws: [fu2018], op: "<=", threshold: 0.0052}}
  - {id: sensor_noise, text: "sensor_noise: fu2018 meets the scenario's bound, max |e| <= 0.02 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [sensor_noise], laws: [fu2018], op: "<=", threshold: 0.02}}
  - {id: supply_12v, text: "supply_12v: fu2018 meets the scenario's bound, max |e| <= 0.003 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [supply_12v], laws: [fu2018], op: "<=", threshold: 0.003}}
  - {id: tabulated_ud, text: "tabulated_ud: fu2018 meets the scenario's bound, max |e| <= 0.005 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [tabulated_ud], laws: [fu2018], op: "<=", threshold: 0.005}}
  - {id: trailer2_line_ideal, text: "trailer2_line_ideal: fu2018_trailer meets the scenario's bound, max |e| <= 1e-08 after 19 s",
     source: ours,
     criterion: {metric: max_e, runs: [trailer2_line_ideal], laws: [fu2018_trailer], op: "<=", threshold: 1e-08}}
  - {id: trailer_sine, text: "trailer_sine: fu2018_trailer meets the scenario's bound, max |e| <= 0.00025 after 10 s",
     source: ours,
     criterion: {metric: max_e, runs: [trailer_sine], laws: [fu2018_trailer], op: "<=", threshold: 0.00025}}
  - {id: unmodelled_friction, text: "unmodelled_friction: fu2018 meets the scenario's bound, max |e| <= 0.02 after 8 s",
     source: ours,
     criterion: {metric: max_e, runs: [unmodelled_friction], laws: [fu2018], op: "<=", threshold: 0.02}}
short:
  # 0.2 s runs judged after 0.1 s: a smoke run of every block
  set: {duration: 0.2, expect.max_error: [{after: 0.1, max: 1.0}]}
