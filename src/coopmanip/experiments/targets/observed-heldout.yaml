# The observed allocation on scenes no constant of the fault estimator was chosen on: the
# other built-in teams (three Jaco2, four Jaco2, UR5 + Jaco2: the issue's bound there, dead
# joints at most 0.4 mm / 2 mrad over [4, 7) s), the paper team with other onsets and
# durations, saturations at other levels, and the paper's collision on the other teams (no
# detection). Every detection must be of the faulty joint.
# Regenerate: coopmanip targets observed-heldout --out docs/targets/observed-heldout
name: the observed allocation on held-out scenes
description: >-
  Dead and saturated joints found without torque sensors on teams, onsets and levels that no
  constant of the estimator was chosen on.
role: held-out
test: ["controller={kind: rigid_chain, allocation: observed}"]
reference: ["controller={kind: rigid_chain, allocation: observed}"]
rows:
  - label: "trio: each of the first five joints of every arm dead for 2 s"
    scenes:
      - {scenario: trio, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 3 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 3 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 3 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 3 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: trio, label: "arm 3 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 4.0e-4
    max_att_rad: 2.0e-3
    max_wrong_detections: 0
  - label: "quad: each of the first five joints of every arm dead for 2 s"
    scenes:
      - {scenario: quad, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 3 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 3 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 3 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 3 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 3 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 2, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 4 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 4 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 4 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 4 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "arm 4 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 3, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 4.0e-4
    max_att_rad: 2.0e-3
    max_wrong_detections: 0
  - label: "mixed: each of the first five joints of every arm dead for 2 s"
    scenes:
      - {scenario: mixed, label: "arm 1 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 1 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 1 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 1 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 1 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 2 joint 1", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 2 joint 2", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 2 joint 3", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 2 joint 4", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "arm 2 joint 5", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 4, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 4.0e-4
    max_att_rad: 2.0e-3
    max_wrong_detections: 0
  - label: "paper team, other onsets and durations (scored over the whole run)"
    scenes:
      - {scenario: paper-nominal, label: "arm 1 joint 2, 2.5-3.5 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 2.5, t_end_s: 3.5}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 3, 5.2-6.0 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 5.2, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 5, 6.3-8.0 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 4, t_start_s: 6.3, t_end_s: 8.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 1, 3.1-3.6 s", set: ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 3.1, t_end_s: 3.6}]"]}
    windows: [all]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_wrong_detections: 0
  - label: "paper team, saturations at other levels"
    scenes:
      - {scenario: paper-nominal, label: "arm 1 joint 2 at 6.0 N m", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 1, limit_nm: 6.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 2 at 3.0 N m", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 1, limit_nm: 3.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 3 at 1.5 N m", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 1.5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 5 at 0.5 N m", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 4, limit_nm: 0.5, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 1 joint 5 at 1.0 N m", set: ["disturbances=[{kind: torque_saturation, arm: 0, joint: 4, limit_nm: 1.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: paper-nominal, label: "arm 2 joint 3 at 6.0 N m", set: ["disturbances=[{kind: torque_saturation, arm: 1, joint: 2, limit_nm: 6.0, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 3.0e-4
    max_att_rad: 1.5e-3
    max_wrong_detections: 0
  - label: "the paper's collision on the other teams: no detection"
    scenes:
      - {scenario: trio, label: "trio, arm 1 joint 4", set: ["disturbances=[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: quad, label: "quad, arm 1 joint 4", set: ["disturbances=[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
      - {scenario: mixed, label: "mixed, arm 1 joint 4", set: ["disturbances=[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"]}
    windows: [during]
    max_pos_m: 0.1
    max_detections: 0
  # added with the moving-residual rule and the floor (fault_observer), which the mixed
  # collision above was looked at for; these four were chosen before either was run on them
  - label: "other collisions on every team: no detection"
    scenes:
      - {scenario: paper-nominal, label: "paper team, arm 2 joint 3, from the side", set: ["disturbances=[{kind: collision, arm: 1, joint: 2, direction: [1, 0, 0], t_start_s: 3.5, t_end_s: 5.0}]"]}
      - {scenario: trio, label: "trio, arm 2 joint 3", set: ["disturbances=[{kind: collision, arm: 1, joint: 2, direction: [0, 1, 0], t_start_s: 5.0, t_end_s: 6.5}]"]}
      - {scenario: quad, label: "quad, arm 3 joint 4, deeper", set: ["disturbances=[{kind: collision, arm: 2, joint: 3, depth_m: 0.02, t_start_s: 4.0, t_end_s: 5.5}]"]}
      - {scenario: mixed, label: "mixed, arm 2 joint 3, from the side", set: ["disturbances=[{kind: collision, arm: 1, joint: 2, direction: [1, 0, 0], t_start_s: 3.0, t_end_s: 4.5}]"]}
    windows: [during]
    max_pos_m: 0.1
    max_detections: 0
