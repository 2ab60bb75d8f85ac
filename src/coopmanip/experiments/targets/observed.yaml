# The observed allocation: joint faults found without joint torque sensors, from the load's
# measured motion (theory §13, coopmanip.control.allocation.fault_observer), with the rigid-chain law.
# The targets of the issue on the paper's team (MuJoCo, exact arms): each of the 12 joints dead
# for 2 s from 4 s, and in turn the paper's 4 N m saturation on it: RMS over [4, 7) s at most
# 0.3 mm / 1.5 mrad and peak at most 1.5 mm, every detection of the faulty joint (none of
# another, none outside the fault); no detection in the undisturbed runs of every built-in team,
# nor under a load wrench or a payload error of +-50 %, nor under the paper's collision (its own
# row: a force no joint can deliver, the team struck); on lab arms (three draws), no detection
# undisturbed or under those disturbances.
# The estimator's constants (window 10 ms, isolation margin 3, the baseline off, the settle and
# offset of the bias test) were worked out on the paper scene's dead joint 3 of arm 1 and on lab
# seed 0 of the same scene, so this file is a selection set; observed-heldout chose nothing.
# Regenerate: coopmanip targets observed --out docs/targets/observed
name: the observed allocation (no torque sensors) with the rigid-chain law
description: >-
  Faults found from the load's motion alone: dead and saturated joints on the paper's team,
  false alarms on every team, on exact and on lab arms.
role: selection
test: ["controller={kind: rigid_chain, allocation: observed}"]
reference: ["controller={kind: rigid_chain, allocation: observed}"]
rows:
  - label: "each joint dead for 2 s, paper team"
    scenes:
      - {scenario: paper-nominal, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_peak_pos_m: 1.5e-3
    max_wrong_detections: 0
  - label: "the paper's 4 N m saturation on each joint, paper team"
    scenes:
      - {scenario: paper-nominal, label: "arm 1 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 0, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 1, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 3, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 4, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 5, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 0, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 3, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 4, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 5, limit_nm: 4.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_peak_pos_m: 1.5e-3
    max_wrong_detections: 0
  - label: "undisturbed, every built-in team: no detection"
    scenes:
      - {scenario: paper-nominal, label: paper-nominal}
      - {scenario: trio, label: trio}
      - {scenario: quad, label: quad}
      - {scenario: mixed, label: mixed}
    windows: [every]
    max_pos_m: 5.0e-5
    max_att_rad: 2.0e-4
    max_detections: 0
  - label: "load-space disturbances are not joint faults: no detection"
    scenes:
      - {scenario: paper-nominal, label: "a load wrench", set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0.5, 0], t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "payload +50 %", set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.5}]"]}
      - {scenario: paper-nominal, label: "payload -50 %", set: ["disturbances=[{kind: payload_mismatch, mass_scale: 0.5}]"]}
    windows: [during]
    max_pos_m: 1.0e-3
    max_detections: 0
  - label: "the paper's collision: no detection"
    scenes:
      - {scenario: paper, label: "collision, arm 1 joint 4", set: ["disturbances=[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 0.1
    max_detections: 0
  - label: "lab arms: no detection undisturbed or under a load-space disturbance"
    scenes:
      - {scenario: paper-nominal, label: "paper-nominal", set: ["plant.realism=lab"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: trio, label: "trio", set: ["plant.realism=lab"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: quad, label: "quad", set: ["plant.realism=lab"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: mixed, label: "mixed", set: ["plant.realism=lab"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: paper-nominal, label: "a load wrench", set: ["plant.realism=lab", "disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0.5, 0], t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: paper-nominal, label: "payload +50 %", set: ["plant.realism=lab", "disturbances=[{kind: payload_mismatch, mass_scale: 1.5}]"], grid: {plant.model_error_seed: [0, 1, 2]}}
      - {scenario: paper-nominal, label: "payload -50 %", set: ["plant.realism=lab", "disturbances=[{kind: payload_mismatch, mass_scale: 0.5}]"], grid: {plant.model_error_seed: [0, 1, 2]}}
    windows: [every]
    max_pos_m: 1.0e-3
    max_detections: 0
