# Beyond the paper: two 7-DoF UFactory xArm7s (redundant arms, theory §14).
# The paper's load, sinusoid and windows; the rigid-chain law with Table I's load rows and the
# sensed allocation; redundant arms hold their initial posture by the null-space task
# (coopmanip.control.rigid_grasp).
name: xarm7
description: >-
  Two UFactory xArm7 arms (7-DoF) facing each other carry the paper's load along the paper's sinusoid; the torque of the second joint of arm 1 saturates for t in [4, 6] s.
team:
  arms: [{arm: xarm7}, {arm: xarm7}]
  base_radius_m: 0.6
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
disturbances:
  - kind: torque_saturation
    arm: 0
    joint: 1
    limit_nm: 5.0     # about 30 % of the undisturbed demand in [4, 6) s (15.1-23.7 N m, rigid-chain law)
    t_start_s: 4.0
    t_end_s: 6.0
duration_s: 10.0
control_period_s: 0.001
plant:
  kind: mujoco
  timestep_s: 0.001
  weld_timeconst_s: 0.002
controller:               # the rigid-chain law (theory §11, §14) and the sensed allocation
  kind: rigid_chain
  allocation: sensed
windows:
  before: {t0: 0.0, t1: 4.0}
  during: {t0: 4.0, t1: 7.0}
  late: {t0: 7.0, t1: 10.0}
  all: {t0: 0.0, t1: 10.0}
notes:
  gains: Table I of the paper's load rows (coopmanip.control.rigid_chain)
