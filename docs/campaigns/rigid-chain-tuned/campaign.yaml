name: rigid-chain-tuned
description: the rigid-chain law with its defaults and with gains tuned on the paper's saturation
scenario: paper-nominal
controllers:
  rigid-chain: ["controller={kind: rigid_chain}"]
  rigid-chain-tuned: ["controller={kind: rigid_chain, gamma_w: [10760, 10760, 10760, 1.883, 1.883, 1.883], dead_zone: 8.18e-05, prediction_rate: 351.9, observer_bandwidth: 233.0}"]
faults:
  kinds: [torque_saturation, joint_failure, torque_bias]
  onset_s: [2.0, 6.0]
  duration_s: [0.5, 3.0]
  level: [0.0, 1.0]
success_rms_m: 0.001
seed: 1
