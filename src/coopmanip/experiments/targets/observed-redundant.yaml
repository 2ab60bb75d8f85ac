# The observed allocation (no torque sensors: the fault estimator on the load's motion, theory
# §13, with the redundant rigid chain of §14, A = G Jbar^T) on the built-in teams with 7-DoF
# arms, exact arms: each joint of the team dead for 2 s from 4 s, RMS over [4, 7) s at most
# 0.3 mm / 1.5 mrad, every detection of the faulty joint; no detection undisturbed, under a
# load wrench or a payload error of +-50 %. The estimator's constants were set on 6-DoF teams;
# one rule (a reversal found W periods running) was found on the xArm7s' arm 1 shoulder here,
# so this file is a selection set.
# Regenerate: coopmanip targets observed-redundant --out docs/targets/observed-redundant
name: the observed allocation on redundant arms
description: >-
  Faults found from the load's motion alone on two Pandas, two xArm7s and a Panda with a
  Jaco2: every joint dead in turn, and no false alarm.
role: selection
test: ["controller={kind: rigid_chain, allocation: observed}"]
reference: ["controller={kind: rigid_chain, allocation: observed}"]
rows:
  - label: "undisturbed and load-space disturbances: no detection"
    scenes:
      - {scenario: panda, label: "panda", set: ["disturbances=[]"]}
      - {scenario: xarm7, label: "xarm7", set: ["disturbances=[]"]}
      - {scenario: panda-jaco2, label: "panda-jaco2", set: ["disturbances=[]"]}
      - {scenario: panda, label: "panda, a load wrench", set: ["disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0.5, 0], t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "panda, payload +50 %", set: ["disturbances=[{kind: payload_mismatch, mass_scale: 1.5}]"]}
      - {scenario: xarm7, label: "xarm7, payload -50 %", set: ["disturbances=[{kind: payload_mismatch, mass_scale: 0.5}]"]}
    windows: [during]
    max_pos_m: 1.0e-3
    max_detections: 0
  - label: "panda: each joint dead for 2 s"
    scenes:
      - {scenario: panda, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 7", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 7", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_wrong_detections: 0
  - label: "xarm7: each joint dead for 2 s"
    scenes:
      - {scenario: xarm7, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 7", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 7", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_wrong_detections: 0
  - label: "panda-jaco2: each joint dead for 2 s"
    scenes:
      - {scenario: panda-jaco2, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 7", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 6", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_wrong_detections: 0
