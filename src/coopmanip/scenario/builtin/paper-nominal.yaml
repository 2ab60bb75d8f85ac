# The paper's test bench (Section IV; theory §8). Every choice the paper leaves open is
# stated here (theory §9).
name: paper-nominal
description: >-
  Two Kinova Jaco2 arms facing each other carry a 2.117 kg load along a sinusoid of all six pose
  components, without disturbance (the reference for the saturated runs).
team:
  arms: [{arm: jaco2}, {arm: jaco2}]
  base_radius_m: 0.75      # bases 1.5 m apart; grasps on the +-x faces of the load
  load_height_m: 0.35      # load CoM height above the bases; sigma_min(J_i) = 0.18 there
load:
  mass_kg: 2.117
  inertia_b_kgm2: [0.0297, 0.0316, 0.0440]
  box_size_m: [0.36, 0.35, 0.22]   # a uniform box of this inertia (geometry only)
reference:
  kind: sinusoid
  amplitude: [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]   # m and rad: the paper gives none
  period_s: 5.0                                   # the paper gives none
  phase_rad: 0.0
  blend_s: 1.0     # quintic blend-in: starts at rest, consistent with the load (theory §10)
disturbances: []
duration_s: 10.0
control_period_s: 0.001
plant:
  kind: mujoco
  timestep_s: 0.001
  weld_timeconst_s: 0.002
controller:
  case: a
  adaptive: true
  feedforward: exact
  gamma_d_reading: literal
windows:
  before: {t0: 0.0, t1: 4.0}
  during: {t0: 4.0, t1: 7.0}
  late: {t0: 7.0, t1: 10.0}
  all: {t0: 0.0, t1: 10.0}
notes:
  gains: Table I of the paper (coopmanip.control.gains.TABLE_I_A / TABLE_I_B)
