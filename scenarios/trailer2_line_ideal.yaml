# n = 5 (issue 20): the robot towing two on-axle trailers
# (models/diffdrive_trailer/scene_trailer2.xml) on the ideal plant (the reduced dynamics
# M̄(q) ν̇ + C̄ ν = B̄ τ of nh_mj/core/trailer_plant.py with the motors), tracked through the
# 5-state chained form by fu2018_trailer. The reference is the chained form's straight
# line: the last axle advancing along +y at 1 m/s on x = 0 (u2d = 0). At the reference
# the voltages are constant, so the zero-order hold is exact there and the error falls
# to the integrator's tolerance (on a snaking reference the hold leaves a floor
# proportional to the control period: docs/theory.md). From rest, the tractor 0.15 m
# aside and 0.1 rad off, the trailers at hitch angles 0.05 rad (θ = 0 faces +y).
description: "Robot towing two trailers, ideal plant: chained straight line at 1 m/s"
plant: ideal
duration: 20.0
robot:
  model: diffdrive_trailer/scene_trailer2.xml
reference:
  kind: chained_sine
  d: [0.5, 0.5]
  speed: 1.0
initial_state:
  pose: [0.15, 1.0, 0.1]
  hitch: [0.05, 0.05]
controller:
  kind: fu2018_trailer
  rate: 500.0
expect:
  max_error:
    - {after: 19.0, max: 1.0e-8}
