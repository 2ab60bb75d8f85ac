# HELD-OUT scenes for the rigid-chain law on LAB arms (plant.realism=lab, theory §12): none
# of these was run before the sensed layer's design and defaults were fixed (they were worked
# out on the paper scene, seed 0, of rigid-chain-lab), and none may be used to choose one.
# Other teams, geometries, references, faulty joints and arms, and other sets of arms (seeds
# 5-7). The bounds are rigid-chain-lab's.
# Regenerate: coopmanip targets rigid-chain-lab-heldout --out docs/targets/rigid-chain-lab-heldout
name: rigid-chain adaptive law on lab arms, held-out scenes
description: >-
  plant.realism=lab, sets of arms 5-7; other teams, geometries and paths undisturbed; faults
  (4 to 6 s) on the trio, the quad and the mixed team with the sensed allocation.
role: held-out
overrides: ["plant.realism=lab"]
test: ["controller={kind: rigid_chain, allocation: sensed}"]
reference: ["controller={kind: rigid_chain, allocation: sensed}", "disturbances=[]"]
rows:
  - label: undisturbed, other geometries and paths
    scenes:
      - {scenario: quad, label: quad radius 0.75 height 0.4, set: ["team.base_radius_m=0.75", "team.load_height_m=0.4"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: paper-nominal, label: paper slow small path, set: ["reference.period_s=7.5", "reference.amplitude=[0.03, 0.03, 0.03, 0.06, 0.06, 0.06]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: trio, label: trio minimum-jerk, set: ["reference={kind: minimum_jerk, displacement: [-0.06, 0.08, 0.05, -0.15, 0.05, -0.1], t0_s: 1.0, duration_s: 2.5}"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: mixed, label: mixed, grid: {plant.model_error_seed: [5, 6, 7]}}
    windows: [every]
    max_pos_m: 5.0e-4
    max_att_rad: 2.0e-3
    max_detections: 0
  - label: faults on other teams, against the undisturbed run
    scenes:
      - {scenario: trio, label: "trio arm 3 joint 2 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: trio, label: "trio arm 2 joint 4 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: quad, label: "quad arm 4 joint 1 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: quad, label: "quad arm 2 joint 3 saturated 3 N m", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 3.0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: mixed, label: "mixed UR5 joint 2 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
      - {scenario: mixed, label: "mixed Jaco2 joint 3 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [5, 6, 7]}}
    windows: [during]
    max_ratio: 1.5
