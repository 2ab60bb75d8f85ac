# Redundant arms on placements no constant was chosen on (theory §14): the rigid-chain law with
# the sensed allocation, every joint of the team dead for 2 s in turn, on other base radii and
# load heights than the built-in scenes' (each placement's IK keeps joint-limit margin along the
# path: 0.19-0.40 rad), and undisturbed in every window; then a dead joint at another onset
# and duration on each built-in scene (scored over the whole run).
# Regenerate: coopmanip targets redundant-heldout --out docs/targets/redundant-heldout
name: redundant arms on held-out placements
description: >-
  Dead joints of Pandas, xArm7s and a Panda with a Jaco2 at base radii and load heights no
  constant was chosen on.
role: held-out
test: ["controller={kind: rigid_chain, allocation: sensed}"]
reference: ["controller={kind: rigid_chain, allocation: limits}"]
rows:
  - label: "undisturbed, every window (the rigid-chain law alone)"
    scenes:
      - {scenario: panda, label: "r 0.6 m, h 0.6 m", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[]"]}
      - {scenario: panda, label: "r 0.7 m, h 0.6 m", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[]"]}
      - {scenario: xarm7, label: "r 0.7 m, h 0.35 m", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[]"]}
      - {scenario: xarm7, label: "r 0.5 m, h 0.5 m", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[]"]}
      - {scenario: panda-jaco2, label: "r 0.8 m, h 0.55 m", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[]"]}
    test: ["controller={kind: rigid_chain}"]
    windows: [every]
    max_pos_m: 5.0e-5
    max_att_rad: 2.0e-4
  - label: "panda at r 0.6 m, h 0.6 m: each joint dead for 2 s"
    scenes:
      - {scenario: panda, label: "arm 1 joint 1", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 2", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 3", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 4", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 5", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 6", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 7", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 1", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 2", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 3", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 4", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 5", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 6", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 7", set: ["team.base_radius_m=0.6", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 1.0e-04
    max_att_rad: 5.0e-04
  - label: "panda at r 0.7 m, h 0.6 m: each joint dead for 2 s"
    scenes:
      - {scenario: panda, label: "arm 1 joint 1", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 2", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 3", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 4", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 5", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 6", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 1 joint 7", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 1", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 2", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 3", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 4", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 5", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 6", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda, label: "arm 2 joint 7", set: ["team.base_radius_m=0.7", "team.load_height_m=0.6", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 1.0e-04
    max_att_rad: 5.0e-04
  - label: "xarm7 at r 0.7 m, h 0.35 m: each joint dead for 2 s"
    scenes:
      - {scenario: xarm7, label: "arm 1 joint 1", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 2", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 3", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 4", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 5", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 6", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 7", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 1", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 2", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 3", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 4", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 5", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 6", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 7", set: ["team.base_radius_m=0.7", "team.load_height_m=0.35", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
  - label: "xarm7 at r 0.5 m, h 0.5 m: each joint dead for 2 s"
    scenes:
      - {scenario: xarm7, label: "arm 1 joint 1", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 2", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 3", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 4", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 5", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 6", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 7", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 1", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 2", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 3", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 4", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 5", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 6", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: xarm7, label: "arm 2 joint 7", set: ["team.base_radius_m=0.5", "team.load_height_m=0.5", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
  - label: "panda-jaco2 at r 0.8 m, h 0.55 m: each joint dead for 2 s"
    scenes:
      - {scenario: panda-jaco2, label: "arm 1 joint 1", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 2", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 3", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 4", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 5", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 6", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 1 joint 7", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 6, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 1", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 2", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 3", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 4", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 5", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: panda-jaco2, label: "arm 2 joint 6", set: ["team.base_radius_m=0.8", "team.load_height_m=0.55", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 5, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 2.0e-04
    max_att_rad: 1.0e-03
  - label: "the built-in scenes, a dead joint at other onsets and durations (the whole run)"
    scenes:
      - {scenario: panda, label: "arm 1 joint 2, 2.5-3.5 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 2.5, t_end_s: 3.5}]"]}
      - {scenario: panda, label: "arm 2 joint 4, 6-9 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 6.0, t_end_s: 9.0}]"]}
      - {scenario: xarm7, label: "arm 1 joint 2, 1.5-4 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 1.5, t_end_s: 4.0}]"]}
      - {scenario: panda-jaco2, label: "the Jaco2's joint 3, 5-8 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 5.0, t_end_s: 8.0}]"]}
    windows: [all]
    max_pos_m: 2.0e-4
    max_att_rad: 1.0e-3
