# Redundant arms (theory §14): the rigid-chain law with the sensed allocation on the built-in
# 7-DoF scenes, each joint of the team dead for 2 s mid-path in turn, then each saturated at 30 %
# of its undisturbed demand (limit_nm = 0.3 x the largest |tau| the joint was sent over [4, 6) s
# undisturbed on that scene, at least 0.01 N m: measured with `coopmanip run SCENE --set
# disturbances=[]`), scored over the fault window plus 1 s. The posture task's gains and the
# null-space torques' cost were set on the panda scene's dead joint 2 of arm 1, so this file is
# a selection set; redundant-heldout chose nothing.
# Regenerate: coopmanip targets redundant --out docs/targets/redundant
name: redundant arms, the rigid-chain law and the sensed allocation
description: >-
  Every joint of two Pandas, a Panda and a Jaco2, and two xArm7s dead in turn, then
  saturated at 30 % of its demand, within 0.1 mm / 0.5 mrad (Pandas) and 0.2 mm / 1 mrad
  (the others) RMS over the fault window plus 1 s.
role: selection
test: ["controller={kind: rigid_chain, allocation: sensed}"]
reference: ["controller={kind: rigid_chain, allocation: limits}"]
rows:
  - label: "undisturbed, every window (the rigid-chain law alone)"
    scenes:
      - {scenario: panda, set: ["disturbances=[]"]}
      - {scenario: panda-jaco2, set: ["disturbances=[]"]}
      - {scenario: xarm7, set: ["disturbances=[]"]}
    test: ["controller={kind: rigid_chain}"]
    windows: [every]
    max_pos_m: 5.0e-5
    max_att_rad: 2.0e-4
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
    max_pos_m: 1.0e-04
    max_att_rad: 5.0e-04
  - label: "panda: each joint saturated at 30 % of its demand for 2 s"
    scenes:
      - {scenario: panda, label: "arm 1 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 0, limit_nm: 0.12, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 1, limit_nm: 2.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 5.36, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 3, limit_nm: 7.38, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 4, limit_nm: 0.77, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 5, limit_nm: 0.13, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 7", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 6, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 0, limit_nm: 0.07, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 1.14, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 5.57, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 3, limit_nm: 7.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 4, limit_nm: 0.44, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 5, limit_nm: 0.46, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 7", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 6, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 1.0e-04
    max_att_rad: 5.0e-04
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
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
  - label: "panda-jaco2: each joint saturated at 30 % of its demand for 2 s"
    scenes:
      - {scenario: panda-jaco2, label: "arm 1 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 0, limit_nm: 0.16, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 1, limit_nm: 4.21, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 8.45, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 3, limit_nm: 5.05, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 4, limit_nm: 0.42, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 5, limit_nm: 0.34, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 7", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 6, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 0, limit_nm: 0.02, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 4.83, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 4.06, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 3, limit_nm: 0.14, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 4, limit_nm: 1.4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 5, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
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
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
  - label: "xarm7: each joint saturated at 30 % of its demand for 2 s"
    scenes:
      - {scenario: xarm7, label: "arm 1 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 0, limit_nm: 0.06, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 1, limit_nm: 7.1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 0.16, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 3, limit_nm: 3.57, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 4, limit_nm: 0.15, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 5, limit_nm: 0.52, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 7", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 6, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 1", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 0, limit_nm: 0.02, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 2", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 6.08, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 3", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 0.18, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 4", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 3, limit_nm: 4.3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 5", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 4, limit_nm: 0.04, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 6", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 5, limit_nm: 0.52, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 7", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 6, limit_nm: 0.01, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
