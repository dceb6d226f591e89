# Region of attraction of fu2018_trailer over the initial hitch angle φ1 = θ0 − θ1 (the
# trailer jackknifed to either side, up to ±1.4 rad of the ±π/2 where the chained form
# breaks down) on the MuJoCo robot towing one trailer, from the start of
# scenarios/trailer_sine.yaml (the tractor 0.33 m beside its reference, θ = 0 faces +y).
# A run converged when max |e_i| stays within the scenario's bound, 2.5e-4 (m, rad; the
# contact-creep floor is 8.7e-5) after 10 s. 15 runs of 14 s.
description: region of attraction of fu2018_trailer over the initial hitch angle
base: trailer_sine
set:
  render.enabled: false
axes:
  - {key: "initial_state.hitch[0]", linspace: [-1.4, 1.4, 15]}
chunk: 8
