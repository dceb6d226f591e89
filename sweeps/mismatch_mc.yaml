# Monte Carlo over the controller's model: 1000 draws of m, I0, Ka, R and KN, each
# uniform within ±20 % of the true value (the factors multiply the law's model only),
# on the paper's scenario, 10 s on MuJoCo. The paper's law is not adaptive: Ka errors
# leave a steady error (0.13 m at ±20 %), the others hardly any.
description: the paper's law under ±20 % errors in m, I0, Ka, R, KN (1000 draws)
base: fu2018_circle
set:
  duration: 10.0
  render.enabled: false
axes:
  - {key: controller.model_mismatch.m, uniform: [0.8, 1.2], draws: 1000}
  - {key: controller.model_mismatch.I0, uniform: [0.8, 1.2], draws: 1000}
  - {key: controller.model_mismatch.Ka, uniform: [0.8, 1.2], draws: 1000}
  - {key: controller.model_mismatch.R, uniform: [0.8, 1.2], draws: 1000}
  - {key: controller.model_mismatch.KN, uniform: [0.8, 1.2], draws: 1000}
combine: zip
seed: 2018
# 4 chunks of 250: a control step's fixed costs (some hundreds of numpy operations) are
# shared by 250 robots, and two workers get two chunks each (the results do not depend on
# the chunk size: tests/test_sweep.py)
chunk: 250
