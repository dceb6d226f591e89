# A 12 V supply. The paper's law has no saturation handling: with the default gear n = 5 it
# asks up to ~18 V near the start, is clipped to 12 V, and never catches the reference (the
# back-EMF at the circle's speed needs 11.25 V of the 12 V, leaving no margin; the robot
# ends ~5 m off). A 3:1 gear lowers the back-EMF at speed to 6.75 V: the law still asks
# up to 23.6 V in the first 0.7 s (clipped), then tracks within the supply. This scenario
# runs that design.
description: "12 V supply with a 3:1 gear: clipped start, then tracks within the limit"
duration: 20.0
reference: {kind: circle, radius: 2.0, rate: 1.0}
initial_state:
  pose: [3.0, 0.0, 0.5]
motors:
  gear: 3.0
  supply: 12.0
expect:
  max_error:
    - {after: 8.0, max: 3.0e-3}
