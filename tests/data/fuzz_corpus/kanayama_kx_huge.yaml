# fuzz: run 0 1 2
# kanayama kx = 1.8e308: the law asks V = inf (the supply clips it to 48 V), the run
# completes and run.mcap holds non-finite V, v_cmd, V_ff in its steps.
description: 'Fu et al. (2018) section IV: circle r = 2 m at 1 rad/s from (3, 0, 0.5)'
duration: 0.2
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state: {pose: [4.707504587380504, -0.5, 0.2932087373079697]}
controller:
  rate: 1000.0
  kind: kanayama
  kanayama: {kx: 1.7976931348623157e+308}
physics: {timestep: 0.001}
