# Legs driven past the 65 degree limit of the robot file, where the paper
# (section 5.4, Fig. 12b) saw the marker leave the cameras' view: the legs
# open from 50 to 72 degrees and back. The agents hold their legs while their
# marker is lost and, after DroneAgentConfig::camera_hold_s, descend
# (failsafe). detection_rate and the agents' holding/failsafe steps report it.
format: fpr-scenario/1
name: wide-legs
description: legs past 65 degrees, where the marker leaves the view
robot: ../robots/ls2n-fpr.yaml
duration_s: 24
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
beyond_leg_limits: true
start:
  position: [0, 0, 1.5]
teleop:
  - {from_s: 3, to_s: 9, legs_deg: [60, 60, 60]}
  - {from_s: 9, to_s: 15, legs_deg: [72, 72, 72]}
  - {from_s: 15, to_s: 24, legs_deg: [50, 50, 50]}
