scenario: paper
objective_m: 0.007863954133676928
trial: 24
set:
  controller.gamma_w.0: 998.1005940854462
  controller.gamma_w.3: 19.93216224909438
  controller.dead_zone: 0.00033454033794185753
