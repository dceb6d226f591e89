# fuzz: run 0 1
# The same run with a seed >= 0 (and one past 2**64): it runs.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.05
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, perfect_state: false}
physics: {timestep: 0.001}
sensor_noise: {seed: 36893488147419103232, current: 1.0}
