# The targets of issue 11 for the rigid-chain adaptive law: the adaptive version (test) against
# its non-adaptive version (reference), every built-in team, MuJoCo unless stated. A SELECTION
# set: the law's defaults (k_o, omega, Gamma_w, the dead zone, the joint-stop hold) were chosen
# on these scenes and on rigid-chain-more's; rigid-chain-heldout holds scenes that chose nothing.
# Absolute bounds (test RMS, mm / mrad) sit about 1.5 x above the worst scene measured under the
# defaults, so that a claim cannot hold by a reference that got worse; the (11b) rows score the
# Lyapunov-derived update alone (the composite term off), which the composite term otherwise
# hides (a sign flip of (11b) moved the disturbed ratios by at most 0.011).
# Regenerate: coopmanip targets rigid-chain --out docs/targets/rigid-chain
name: rigid-chain adaptive law against its non-adaptive version
role: selection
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
    max_pos_m: 2.5e-5
    max_att_rad: 7.0e-5
    floor_pos_m: 5.0e-6
    floor_att_rad: 2.0e-5
  - label: undisturbed, paper geometry
    scenes:
      - scenario: paper-nominal
        label: paper
        grid: {team.base_radius_m: [0.7, 0.85], team.load_height_m: [0.25, 0.35, 0.45]}
    windows: [every]
    max_ratio: 1.2
    floor_pos_m: 5.0e-6
    floor_att_rad: 2.0e-5
    note: No absolute bound. (Base radius 0.6 m was in this grid until the IK refused a reference path that leaves the joint range; at 0.6 m the Jaco2's joints 2 and 4 pass their limits by 0.07-0.33 rad along the path.)
  - label: load wrench [5, 0, -10, 0, 0, 1]
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 2.0e-5
    max_att_rad: 6.0e-5
  - label: payload 30 % heavier than the model
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.3}]"]
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 1.5e-5
    max_att_rad: 6.0e-5
  - label: torque bias 3 N m, arm 1 joint 3
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["disturbances=[{kind: torque_bias, arm: 0, joint: 2, bias_nm: 3.0, t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
    max_pos_m: 8.0e-5
    max_att_rad: 3.3e-4
  - label: load wrench on the rigid-chain plant
    scenes: [{scenario: paper-nominal, label: paper, set: ["plant={kind: rigid_chain}"]}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.1
    max_pos_m: 1.5e-5
    max_att_rad: 2.5e-5
  - label: the paper's saturation, allocation from the actuator limits only
    scenes: [{scenario: paper}]
    set: ["controller.allocation=limits"]
    windows: [during]
    max_ratio: 0.3333
    max_pos_m: 2.0e-3
    max_att_rad: 1.35e-3
    note: The paper's 4 N m saturation of arm 1, joint 3 in [4, 6) s, scored over [4, 7) s.
  - label: (11b) alone, payload 30 % heavier
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}]
    set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.3}]", "controller.prediction_rate=0",
          "controller.gamma_w=[3000, 3000, 3000, 4, 4, 4]"]
    windows: [late]
    max_ratio: 0.3333
    note: The composite term off and Gamma_w at (11b)'s own gains (3000 / 4), so that the tracking-error update is scored alone.
  - label: (11b) alone, load wrench
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: paper-nominal, label: paper rigid-chain plant, set: ["plant={kind: rigid_chain}"]}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]",
          "controller.prediction_rate=0", "controller.gamma_w=[3000, 3000, 3000, 4, 4, 4]"]
    windows: [late]
    max_ratio: 0.3333
