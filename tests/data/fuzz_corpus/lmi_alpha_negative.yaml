# fuzz: validate 2
# controller.fu2018.lmi.alpha < 0 passed the schema (a union has no bound) and the
# Options class's own check raised ValueError: a traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller:
  rate: 1000.0
  fu2018: {lmi: {alpha: -1.0}}
physics: {timestep: 0.001}
