# fuzz: validate 0 2
# A line at 1.8e308 m/s: numpy's "RuntimeWarning: overflow encountered in divide" (two
# lines, feasibility.py) on stderr before the warning "needs inf V".
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: line, speed: 1.7976931348623157e+308}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, kind: kanayama}
physics: {timestep: 0.001}
