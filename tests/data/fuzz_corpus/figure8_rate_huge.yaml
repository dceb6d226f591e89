# fuzz: validate 0 2
# A figure eight at 1.8e308 rad/s: a·w**2 in FigureEight.sample overflowed, an
# OverflowError traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: figure8, size: 9999.999999999998, rate: 1.7976931348623157e+308}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, kind: kanayama}
physics: {timestep: 0.001}
