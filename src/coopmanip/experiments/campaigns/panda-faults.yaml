# Random single-joint faults on the panda scene (two 7-DoF Franka Pandas, the paper's load and
# sinusoid, 10 s at 1 kHz; theory §14): any of the 14 joints saturates (level 0-100 % of its
# undisturbed peak demand), fails free, or gets a torque bias (0-100 % of the demand, either
# sign), from a random onset in [2, 6] s for 0.5-3 s, as in paper-faults. The controller kinds
# that run on redundant arms with their posture task, with and without the sensed allocation
# (internal wrenches and null-space torques); the fault estimators without torque sensors
# (observed, fused) need 6-DoF arms. Success: the load stays within 1 mm RMS from the onset on.
name: panda-faults
description: random single-joint faults on the panda scene (two 7-DoF Pandas)
scenario: panda
controllers:
  A-base: ["controller={case: a, adaptive: false}"]
  traditional: ["controller={kind: traditional}"]
  rigid-chain: ["controller={kind: rigid_chain}"]
  traditional+sensed: ["controller={kind: traditional, allocation: sensed}"]
  rigid-chain+sensed: ["controller={kind: rigid_chain, allocation: sensed}"]
faults:
  kinds: [torque_saturation, joint_failure, torque_bias]
  onset_s: [2.0, 6.0]
  duration_s: [0.5, 3.0]
  level: [0.0, 1.0]
success_rms_m: 0.001
seed: 0
