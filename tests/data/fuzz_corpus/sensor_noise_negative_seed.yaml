# fuzz: validate 2
# sensor_noise.seed < 0 passed the schema (any int) and numpy's default_rng raised
# ValueError ("expected non-negative integer") at the start of the run: a traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, perfect_state: false}
physics: {timestep: 0.001}
sensor_noise: {seed: -2, current: 1.0}
