# fuzz: validate 2
# A circle at the least normal rate, 2.2e-308 rad/s: its period 2π/rate is inf, the
# band check samples linspace(0, inf) (nan), numpy prints RuntimeWarnings on stderr and
# the error says "D = nan, T = nan".
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: circle, radius: 0.001, rate: 2.2250738585072014e-308}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0}
physics: {timestep: 0.001}
