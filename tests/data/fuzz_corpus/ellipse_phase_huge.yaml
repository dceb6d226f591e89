# fuzz: validate 0 2
# An ellipse's phase of -1.8e308 rad: 2·s overflows to -inf in Ellipse._g and
# math.sin(-inf) raised ValueError (math domain error): a traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: ellipse, a: 5.2053674217677335, b: 3.642584653185141, rate: 1.6358041171155622, phase: -1.7976931348623157e+308}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0}
physics: {timestep: 0.001}
