# fuzz: run 0 1 2
# sensor_noise.velocity std 1.8e308: numpy's "RuntimeWarning: overflow encountered in
# multiply" (task.py, two lines) on stderr before the one-line "diverged" error.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.1
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [3.0, 0.0, 0.5]}
controller: {rate: 1000.0, kind: fu2018_torque, perfect_state: false}
physics: {timestep: 0.001}
sensor_noise: {seed: 0, velocity: [1.0000000000000002, 1.7976931348623157e+308], pose: [1.0, 1.0, 0.0], motor_speed: 1.082105704593678}
