# The paper's circle on a slippery floor, wheel friction 0.5 instead of 1.5. From the
# paper's initial state the law asks ~1.3 g of traction, so the wheels spin at first and
# the robot is not where the kinematic model thinks; once the demand falls below 0.5 g
# they grip again (cornering needs 0.2 g) and the law converges from where it then is.
# At friction 0.4 the law loses the robot for good (tests/test_scenarios.py measures it).
description: "Paper's circle on a slippery floor (wheel friction 0.5): wheel spin, recovery"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
robot:
  wheel_friction: 0.5
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
