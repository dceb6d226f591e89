# The paper's circle with the controller's back-EMF constant Ka 20 % too low. The paper's
# law then leaves a steady error (its current loop settles at ζ = K̃a ω / Λ);
# fu2018_adaptive estimates Ka (and, slowly, R) online with update laws from an extended
# Lyapunov function (docs/beyond-the-paper.md). The circle's steady motor speeds excite
# Ka. Measured, beside the paper's law, and where K̂a and R̂ end:
# docs/studies/beyond_the_paper/study.md (blocks ka_*, estimates_ka_*).
description: "Paper's circle, controller Ka -20 %, adaptive Ka/R: no steady error"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
controller:
  kind: fu2018_adaptive
  model_mismatch: {Ka: 0.8}
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
    - {after: 15.0, max: 2.0e-3}
