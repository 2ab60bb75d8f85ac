# HELD-OUT scenes for the rigid-chain adaptive law: none of these was run before the law's
# defaults were fixed, and none may be used to choose one (tune on rigid-chain and
# rigid-chain-more, the selection sets). The claims and bounds are the selection file's, row
# kind by row kind (ratio 1.2 undisturbed, 1/3 disturbed, 1/10 on the rigid-chain plant, the
# same absolute bounds); other teams, geometries, joints, signs, magnitudes and directions.
# tests/test_targets.py holds the three files free of shared runs.
# Regenerate: coopmanip targets rigid-chain-heldout --out docs/targets/rigid-chain-heldout
name: rigid-chain adaptive law on held-out scenes
description: >-
  scenes that chose no default: other geometries, references, joints, signs and sizes; a
  constant disturbance from 2.5 or 3 s, scored over [7, 10) s unless stated.
role: held-out
overrides: ["controller={kind: rigid_chain}"]
test: ["controller.adaptive=true"]
reference: ["controller.adaptive=false"]
rows:
  - label: undisturbed, other geometry and path
    scenes:
      - {scenario: quad, label: quad radius 0.75 height 0.4, set: ["team.base_radius_m=0.75", "team.load_height_m=0.4"]}
      - {scenario: paper-nominal, label: paper slow small path, set: ["reference.period_s=7.5", "reference.amplitude=[0.03, 0.03, 0.03, 0.06, 0.06, 0.06]"]}
      - {scenario: trio, label: trio minimum-jerk, set: ["reference={kind: minimum_jerk, displacement: [-0.06, 0.08, 0.05, -0.15, 0.05, -0.1], t0_s: 1.0, duration_s: 2.5}"]}
    windows: [every]
    max_ratio: 1.2
    max_pos_m: 2.5e-5
    max_att_rad: 7.0e-5
    floor_pos_m: 5.0e-6
    floor_att_rad: 2.0e-5
  - label: load wrench, other directions and teams
    scenes:
      - {scenario: quad, label: quad, set: ["disturbances=[{kind: load_wrench, wrench_w: [0, -6, 3, 0.5, 0, -0.5], t_start_s: 2.5, t_end_s: 10.0}]"]}
      - {scenario: mixed, label: mixed, set: ["disturbances=[{kind: load_wrench, wrench_w: [4, 4, -4, 0, 0.5, 0], t_start_s: 3.0, t_end_s: 10.0}]"]}
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 2.0e-5
    max_att_rad: 6.0e-5
  - label: payload errors, other sizes
    scenes:
      - {scenario: mixed, label: mixed x1.2, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.2}]"]}
      - {scenario: paper-nominal, label: paper x0.8, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 0.8}]"]}
      - {scenario: trio, label: trio x1.4, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.4}]"]}
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 1.5e-5
    max_att_rad: 6.0e-5
  - label: torque bias, other joints, signs and sizes
    scenes:
      - {scenario: trio, label: trio a2j2 2.5, set: ["disturbances=[{kind: torque_bias, arm: 1, joint: 1, bias_nm: 2.5, t_start_s: 3.0, t_end_s: 10.0}]"]}
      - {scenario: mixed, label: mixed a2j4 -1.5 (Jaco2), set: ["disturbances=[{kind: torque_bias, arm: 1, joint: 3, bias_nm: -1.5, t_start_s: 3.0, t_end_s: 10.0}]"]}
      - {scenario: paper-nominal, label: paper a2j1 4, set: ["disturbances=[{kind: torque_bias, arm: 1, joint: 0, bias_nm: 4.0, t_start_s: 3.0, t_end_s: 10.0}]"]}
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 8.0e-5
    max_att_rad: 3.3e-4
  - label: rigid-chain plant, load wrench, quad
    scenes: [{scenario: quad, set: ["plant={kind: rigid_chain}"]}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [0, -6, 3, 0.5, 0, -0.5], t_start_s: 2.5, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.1
    max_pos_m: 1.5e-5
    max_att_rad: 2.5e-5
  - label: saturation of other joints, limits allocation
    scenes:
      - {scenario: paper, label: paper a2j3 4 Nm, set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: trio a2j2 3 Nm, set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 3.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
    set: ["controller.allocation=limits"]
    windows: [during]
    max_ratio: 0.3333
  - label: (11b) alone, payload errors
    scenes:
      - {scenario: paper-nominal, label: paper x0.8, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 0.8}]"]}
      - {scenario: mixed, label: mixed x1.2, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.2}]"]}
    set: ["controller.prediction_rate=0", "controller.gamma_w=[3000, 3000, 3000, 4, 4, 4]"]
    windows: [late]
    max_ratio: 0.3333
