# The paper's experiment I (section 5.2, Fig. 5a and 7): teleoperated precise
# positioning to a target hanging in the air and pick-up of the 0.4 kg load
# suspended from it, within 45 s, with a flat platform and legs at 50 degrees
# (the configuration that keeps the marker in view of every camera). Each
# drone flies on its own camera, filter and zeta from its peers; the
# simulated operator watches the platform, as the paper's human does, and
# corrects the scripted approach. Success, as in Fig. 7: the platform within
# 15 cm of the target at the end.
format: fpr-scenario/1
name: experiment1
description: teleoperated positioning to a hanging target and pick-up of 0.4 kg (paper, experiment I)
robot: ../robots/ls2n-fpr.yaml
duration_s: 45
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
start:
  position: [0, 0, 1.5]
target: [0.8, 0.4, 1.6]
load: {target: [0.8, 0.4, 1.6], mass: 0.4, pickup_radius: 0.05, settle_s: 3}
success: {final_error_m: 0.15}
operator: {gain: 1.0, integral_gain: 0.3, max_speed: 0.6}
teleop:
  # Towards the target over 10 s, then hold there until the end.
  - {from_s: 3, to_s: 13, v_H: [0.08, 0.04, 0.01]}
