scenario: paper
objective_m: 0.006207773378063898
trial: 25
set:
  controller.gains_b.G7.joint: 0.1826728264285558
  controller.gains_b.G7.last_joint: 247.26063164973976
  controller.gains_b.G5.load_pos: 95.20564742069321
  controller.gains_b.G4.load_pos: 2.2055182926806998
