# fuzz: validate 0 2
# A figure eight at 2.2e-308 rad/s (kanayama, which needs no band): planar_sample's
# u1 = c / g divided by zero: a ZeroDivisionError traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: figure8, size: 5092.762792250032, rate: 2.2250738585072014e-308}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, kind: kanayama}
physics: {timestep: 0.001}
