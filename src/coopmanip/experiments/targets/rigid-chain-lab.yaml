# The rigid-chain adaptive law on LAB arms and sensors (plant.realism=lab, theory §12): arms
# that differ from their URDF (masses, inertias, centres of mass), joint friction, rotor
# inertia, a lagging motor, a loop delay, quantised encoders, noisy rates and torque sensors with
# offsets, drifts and scale errors; 5 draws of the arms' errors (plant.model_error_seed).
# The targets of the realism issue: undisturbed, every built-in team, with and without the
# sensed allocation, RMS <= 0.5 mm / 2 mrad in every window and no fault detection; with the
# sensed allocation, the paper's saturation and a dead joint (either arm, any of its first
# four joints) cost at most 1.5x the same controller's undisturbed lab run over [4, 7) s.
# The sensed layer's design (its calibration, the candidate responses, the threshold) was
# worked out on seed 0 of the paper scene under these faults, so the file is a selection set;
# the other teams and seeds 1-4 chose nothing (the test test_targets.py keeps it apart from
# the held-out file).
# Regenerate: coopmanip targets rigid-chain-lab --out docs/targets/rigid-chain-lab
name: rigid-chain adaptive law on lab arms
description: >-
  plant.realism=lab, five draws of the arms' errors (plant.model_error_seed 0-4); the
  controller keeps the nominal URDF. Undisturbed: absolute bounds and no fault detection.
  Faults (with the sensed allocation, 4 to 6 s): at most 1.5x the undisturbed run, over [4, 7) s.
role: selection
overrides: ["plant.realism=lab"]
test: ["controller={kind: rigid_chain}"]
reference: ["controller={kind: rigid_chain}"]
rows:
  - label: undisturbed, without the allocation
    scenes:
      - {scenario: paper-nominal, label: paper, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: trio, label: trio, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: quad, label: quad, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: mixed, label: mixed, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
    test: ["controller={kind: rigid_chain, allocation: none}"]
    windows: [every]
    max_pos_m: 5.0e-4
    max_att_rad: 2.0e-3
  - label: undisturbed, with the sensed allocation
    scenes:
      - {scenario: paper-nominal, label: paper, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: trio, label: trio, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: quad, label: quad, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: mixed, label: mixed, grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
    test: ["controller={kind: rigid_chain, allocation: sensed}"]
    windows: [every]
    max_pos_m: 5.0e-4
    max_att_rad: 2.0e-3
    max_detections: 0
  - label: faults with the sensed allocation, against its undisturbed run
    scenes:
      - {scenario: paper-nominal, label: "the paper's saturation", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 1 joint 1 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 1 joint 2 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 1 joint 3 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 1 joint 4 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 2 joint 1 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 2 joint 2 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 2 joint 3 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
      - {scenario: paper-nominal, label: "arm 2 joint 4 dead", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2, 3, 4]}}
    test: ["controller={kind: rigid_chain, allocation: sensed}"]
    reference: ["controller={kind: rigid_chain, allocation: sensed}", "disturbances=[]"]
    windows: [during]
    max_ratio: 1.5
