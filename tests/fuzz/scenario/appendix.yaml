# The paper's appendix (Fig. 13-16): velocity teleoperation of the
# decentralized controller with the relative pose disturbed by white noise of
# 4 cm and 4 degrees and the quadrotors' velocities by 0.05 m/s per axis (the
# sensors' default). No camera: the noisy truth stands in for the estimation.
format: fpr-scenario/1
name: appendix
description: velocity teleoperation under the appendix's estimation noise (4 cm, 4 deg, 0.05 m/s)
robot: ../robots/ls2n-fpr.yaml
duration_s: 40
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: noisy-truth}
sensors: {velocity_noise_m_s: 0.05}
start:
  position: [0, 0, 1.5]
teleop:
  - {from_s: 3, to_s: 8, v_H: [0.2, 0, 0]}
  - {from_s: 10, to_s: 15, v_H: [0, 0.2, 0]}
  - {from_s: 17, to_s: 22, v_H: [-0.2, -0.2, 0]}
  - {from_s: 24, to_s: 28, v_H: [0, 0, 0.1]}
  - {from_s: 30, to_s: 34, v_H: [0, 0, -0.1], yaw_rate_deg_s: 10}
