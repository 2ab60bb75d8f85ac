# The targets of issue 11 for the rigid-chain adaptive law: the adaptive version (test) against
# its non-adaptive version (reference), every built-in team, MuJoCo unless stated.
# Regenerate: coopmanip targets rigid-chain --out docs/targets/rigid-chain
name: rigid-chain adaptive law against its non-adaptive version
description: >-
  10 s of the paper's sinusoid; a constant disturbance from 3 s to the end; scored over the
  late window [7, 10) s unless stated.
overrides: ["controller={kind: rigid_chain}"]
test: ["controller.adaptive=true"]
reference: ["controller.adaptive=false"]
rows:
  - label: undisturbed, every team
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    windows: [every]
    max_ratio: 1.2
  - label: undisturbed, paper geometry
    scenes:
      - scenario: paper-nominal
        label: paper
        grid: {team.base_radius_m: [0.6, 0.7, 0.85], team.load_height_m: [0.25, 0.35, 0.45]}
    windows: [every]
    max_ratio: 1.2
  - label: load wrench [5, 0, -10, 0, 0, 1]
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
  - label: payload 30 % heavier than the model
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.3}]"]
    windows: [late]
    max_ratio: 0.3333
  - label: torque bias 3 N m, arm 1 joint 3
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: torque_bias, arm: 0, joint: 2, bias_nm: 3.0, t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
  - label: load wrench on the rigid-chain plant
    scenes: [{scenario: paper-nominal, label: paper, set: ["plant={kind: rigid_chain}"]}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.1
  - label: the paper's saturation, allocation from the actuator limits only
    scenes: [{scenario: paper}]
    set: ["controller.allocation=limits"]
    windows: [during]
    max_ratio: 0.3333
    note: The paper's 4 N m saturation of arm 1, joint 3 in [4, 6) s, scored over [4, 7) s.
