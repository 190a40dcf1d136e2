# Legs driven past the 65 degree limit of the robot file, where the paper
# (section 5.4, Fig. 12b) saw marker detections lost: the legs open from 50
# to 60, 66 and 70 degrees. At 66 degrees the marker is at the edge of the
# cameras' views (detections lost now and then, bridged by the filter and
# the agents' hold); at 70 degrees it leaves them: after
# DroneAgentConfig::camera_hold_s the failsafe levels the platform, brings
# the legs back to nominal, descends and lands. detection_rate and the
# agents' holding / failsafe steps report it. (At 72 degrees, in one seed of
# three, the two blind agents' hold diverged before the failsafe took over.)
format: fpr-scenario/1
name: wide-legs
description: legs past 65 degrees, where the marker leaves the view
robot: ../robots/ls2n-fpr.yaml
duration_s: 30
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
beyond_leg_limits: true
start:
  position: [0, 0, 1.5]
teleop:
  - {from_s: 3, to_s: 9, legs_deg: [60, 60, 60]}
  - {from_s: 9, to_s: 15, legs_deg: [66, 66, 66]}
  - {from_s: 15, to_s: 21, legs_deg: [70, 70, 70]}
  - {from_s: 21, to_s: 30, legs_deg: [50, 50, 50]}
