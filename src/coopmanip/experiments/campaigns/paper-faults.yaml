# Random single-joint faults on the paper's scene (two Jaco2, the 2.117 kg load, the paper's
# sinusoid, 10 s at 1 kHz): any joint of any arm saturates (level 0-100 % of its undisturbed
# peak demand), fails free, or gets a torque bias (0-100 % of the demand, either sign), from a
# random onset in [2, 6] s for 0.5-3 s. Every controller kind, with and without the sensed
# allocation where it matters, and the rigid-chain law with the observed allocation (no torque
# sensors: the fault estimator on the load's motion, theory §13) and with the fused one (the
# same, and a per-joint momentum residual from wrist force/torque sensors). Success: the load
# stays within 1 mm RMS from the onset on.
name: paper-faults
description: random single-joint faults on the paper's scene, every controller kind
scenario: paper-nominal
controllers:
  A-base: ["controller.case=a", "controller.adaptive=false"]
  A-adaptive: ["controller.case=a", "controller.adaptive=true"]
  B-base: ["controller.case=b", "controller.adaptive=false"]
  traditional: ["controller={kind: traditional}"]
  decentralized: ["controller={kind: decentralized}"]
  rigid-chain: ["controller={kind: rigid_chain}"]
  traditional+sensed: ["controller={kind: traditional, allocation: sensed}"]
  rigid-chain+sensed: ["controller={kind: rigid_chain, allocation: sensed}"]
  rigid-chain+observed: ["controller={kind: rigid_chain, allocation: observed}"]
  rigid-chain+fused: ["controller={kind: rigid_chain, allocation: fused}", "plant.wrist_force_torque=true"]
faults:
  kinds: [torque_saturation, joint_failure, torque_bias]
  onset_s: [2.0, 6.0]
  duration_s: [0.5, 3.0]
  level: [0.0, 1.0]
success_rms_m: 0.001
seed: 0
