# The observed allocation (no torque sensors) on lab arms (the `lab` realism profile: link
# masses and inertias off by up to 10 %, friction, a 1 ms motor lag, one period's loop delay,
# sensor noise): each of the first four joints of each arm of the paper's team dead for 2 s from
# 4 s, three model-error draws not used elsewhere (seeds 3-5). RMS over [4, 7) s at most 1 mm,
# every detection of the faulty joint. The two rules changed for lab arms (the margin on the
# window's summed residual; a reversal needs a full window) were found on seed 3's dead
# shoulder and elbow of arm 2, so this file is a selection set.
# Regenerate: coopmanip targets observed-lab --out docs/targets/observed-lab
name: the observed allocation (no torque sensors) on lab arms, dead joints
description: >-
  A dead joint found from the load's motion alone on arms that differ from their model: each
  of the paper team's first four joints per arm, three draws of the arms' errors.
role: selection
test: ["controller={kind: rigid_chain, allocation: observed}"]
reference: ["controller={kind: rigid_chain, allocation: observed}"]
rows:
  - label: "lab arms: each of the first four joints dead for 2 s, paper team"
    scenes:
      - {scenario: paper-nominal, label: "arm 1 joint 1", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 1 joint 2", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 1 joint 3", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 1 joint 4", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 2 joint 1", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 0, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 2 joint 2", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 2 joint 3", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
      - {scenario: paper-nominal, label: "arm 2 joint 4", set: ["plant.realism=lab", "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"], grid: {plant.model_error_seed: [3, 4, 5]}}
    windows: [during]
    max_pos_m: 1.0e-3
    max_wrong_detections: 0
  - label: "harsh arms (twice lab's errors), every built-in team undisturbed: no detection"
    scenes:
      - {scenario: paper-nominal, label: "paper-nominal", set: ["plant.realism=harsh"]}
      - {scenario: trio, label: "trio", set: ["plant.realism=harsh"]}
      - {scenario: quad, label: "quad", set: ["plant.realism=harsh"]}
      - {scenario: mixed, label: "mixed", set: ["plant.realism=harsh"]}
      - {scenario: panda, label: "panda", set: ["plant.realism=harsh", "disturbances=[]"]}
      - {scenario: panda-jaco2, label: "panda-jaco2", set: ["plant.realism=harsh", "disturbances=[]"]}
      - {scenario: xarm7, label: "xarm7", set: ["plant.realism=harsh", "disturbances=[]"]}
    windows: [every]
    max_pos_m: 5.0e-3
    max_detections: 0
