# Beyond the paper: a heterogeneous team (UR5 + Jaco2).
# Gains: Table I applied per component kind to every arm (coopmanip.control.gains): load
# rows as in the paper, each arm's grasp-point rows the paper's EE values, every joint but each
# arm's last 60.5 and the last 300 (case B), d and delta rows per arm and per joint.
name: mixed
description: >-
  A UR5 and a Kinova Jaco2 facing each other across the paper's load (a heterogeneous team), the paper's sinusoid, no disturbance.
team:
  arms: [{arm: ur5}, {arm: jaco2}]
  base_radius_m: 0.75      # bases on a circle around the load, each facing its centre
  load_height_m: 0.35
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
