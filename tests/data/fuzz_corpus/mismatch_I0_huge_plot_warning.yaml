# fuzz: run 0 1 2
# controller.model_mismatch.I0 = 1.8e308 (fu2018_bounded): matplotlib's "RuntimeWarning:
# overflow encountered in multiply" (ticker.py, two lines) on stderr from the plots.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.07422617853145246
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller:
  rate: 1000.0
  kind: fu2018_bounded
  model_mismatch: {I0: 1.7976931348623157e+308}
  fu2018_bounded: {heading_bound: 1.2570133745218284}
physics: {timestep: 0.001}
