# The rigid-chain adaptive law on scenes the issue's targets do not name: other joints, signs
# and sizes of a torque bias, other teams under it, a faster and larger path, a minimum-jerk
# move, other geometries, other payload errors, other wrench directions, a shoulder saturation.
# The bounds are the issue's (1.2 undisturbed, 1/3 disturbed, 1/10 on the rigid-chain plant).
# A SELECTION set, as rigid-chain is: the law's defaults were chosen on these scenes too, so
# they measure nothing about other scenes (rigid-chain-heldout does). The UR5 + Jaco2 bias of
# 3 N m on arm 1 joint 3 was a second copy of a rigid-chain scene and is gone.
# Regenerate: coopmanip targets rigid-chain-more --out docs/targets/rigid-chain-more
name: rigid-chain adaptive law on scenes outside the issue's targets
description: other joints, magnitudes, references, geometries, payloads and plants
role: selection
overrides: ["controller={kind: rigid_chain}"]
test: ["controller.adaptive=true"]
reference: ["controller.adaptive=false"]
rows:
  - label: undisturbed, faster sinusoid (2.5 s) and larger (0.08 m / 0.15 rad)
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: quad}, {scenario: mixed}]
    set: ["reference.period_s=2.5", "reference.amplitude=[0.08, 0.08, 0.08, 0.15, 0.15, 0.15]"]
    windows: [every]
    max_ratio: 1.2
  - label: undisturbed, minimum-jerk move and hold
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: mixed}]
    set: ["reference={kind: minimum_jerk, displacement: [0.1, -0.05, 0.08, 0.1, -0.1, 0.2], t0_s: 0.5, duration_s: 2.0}"]
    windows: [every]
    max_ratio: 1.2
  - label: undisturbed, other geometry
    scenes:
      # (the trio at base radius 0.65 m, load height 0.3 m is refused by the IK since it checks
      # the joint range along the path: arm 2 passes a limit by 0.066 rad; the other three kept)
      - scenario: trio
        grid: {team.base_radius_m: [0.8], team.load_height_m: [0.3, 0.45]}
      - scenario: trio
        label: trio base_radius_m=0.65, load_height_m=0.45
        set: ["team.base_radius_m=0.65", "team.load_height_m=0.45"]
      - scenario: mixed
        grid: {team.base_radius_m: [0.65, 0.8], team.load_height_m: [0.3, 0.45]}
    windows: [every]
    max_ratio: 1.2
  - label: torque bias, other joints and sizes
    scenes:
      - scenario: paper-nominal
        label: paper a2j5 -2
        set: ["disturbances=[{kind: torque_bias, arm: 1, joint: 4, bias_nm: -2.0, t_start_s: 3.0, t_end_s: 10.0}]"]
      - scenario: paper-nominal
        label: paper a1j2 5
        set: ["disturbances=[{kind: torque_bias, arm: 0, joint: 1, bias_nm: 5.0, t_start_s: 3.0, t_end_s: 10.0}]"]
      - scenario: trio
        label: trio a3j1 3
        set: ["disturbances=[{kind: torque_bias, arm: 2, joint: 0, bias_nm: 3.0, t_start_s: 3.0, t_end_s: 10.0}]"]
      - scenario: quad
        label: quad a4j4 1
        set: ["disturbances=[{kind: torque_bias, arm: 3, joint: 3, bias_nm: 1.0, t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
  - label: load wrench, other directions
    scenes: [{scenario: paper-nominal, label: paper}, {scenario: trio}, {scenario: mixed}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [-3, 8, 4, 1, -0.5, 0], t_start_s: 2.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.3333
  - label: payload 50 % heavier, 30 % lighter
    scenes:
      - {scenario: paper-nominal, label: paper x1.5, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.5}]"]}
      - {scenario: trio, label: trio x0.7, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 0.7}]"]}
      - {scenario: quad, label: quad x1.5, set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.5}]"]}
    windows: [late]
    max_ratio: 0.3333
  - label: rigid-chain plant, load wrench, trio and mixed
    scenes: [{scenario: trio, set: ["plant={kind: rigid_chain}"]}, {scenario: mixed, set: ["plant={kind: rigid_chain}"]}]
    set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3.0, t_end_s: 10.0}]"]
    windows: [late]
    max_ratio: 0.1
  - label: saturation of other joints, limits allocation
    scenes:
      - {scenario: paper, label: paper a2j2 6 Nm, set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 6.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: trio a1j3 4 Nm, set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
    set: ["controller.allocation=limits"]
    windows: [during]
    max_ratio: 0.3333
