# Teleoperation: the operator's velocity commands (eq. 27) in the platform's
# flat frame, then yaw, roll/pitch and leg-angle commands, each through the
# 1 Hz reference filter. ASSUMPTION: the paper's appendix gives the kind of
# commands, not a time series; these are of the same size.
format: fpr-scenario/1
name: teleop
description: velocity, yaw-rate, attitude and leg-angle commands
robot: ../robots/ls2n-fpr.yaml
duration_s: 40
metrics_from_s: 1
start:
  position: [0, 0, 1.5]
teleop_cutoff_hz: 1.0
teleop:
  - {from_s: 2, to_s: 6, v_H: [0.2, 0, 0]}
  - {from_s: 6, to_s: 10, v_H: [0, 0.2, 0.1]}
  - {from_s: 10, to_s: 14, v_H: [-0.2, -0.2, -0.1]}
  - {from_s: 16, to_s: 22, yaw_rate_deg_s: 15}
  - {from_s: 24, to_s: 30, roll_deg: 5, pitch_deg: -4}
  - {from_s: 31, to_s: 38, legs_deg: [45, 55, 50]}
