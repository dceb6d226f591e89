# fuzz: validate 0 2
# motors.gear = 2.2e-308 (the least normal number, accepted): gear * gear underflows to
# 0 and the speed loop's motor_inertia divided by it, a ZeroDivisionError traceback.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, kind: kanayama}
physics: {timestep: 0.001}
motors: {gear: 2.2250738585072014e-308}
