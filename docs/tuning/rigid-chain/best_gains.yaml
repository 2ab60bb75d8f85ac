scenario: paper
# the tune ran under this --set; the file of that time did not record it (added by hand)
overrides: ['controller={kind: rigid_chain}']
objective_m: 0.000612848072097671
trial: 26
set:
  controller.gamma_w.0: 10760.112708509394
  controller.gamma_w.3: 1.8825589421922824
  controller.dead_zone: 8.178954570375703e-05
  controller.prediction_rate: 351.94708148268137
  controller.observer_bandwidth: 233.02676610774162
