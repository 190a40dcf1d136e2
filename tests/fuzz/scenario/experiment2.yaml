# The paper's experiment II (section 5.3, Fig. 5b, 10 and 11): contact with a
# 30 x 30 cm board at 5 N. As in the paper, the platform's x/y come from the
# target's relative pose (here the simulated operator on the target's
# position, x and y only), while the height, the desired force and the
# configuration follow the operator's script: rise under the board, then push
# it with 5 N along the platform's normal. Each drone flies on its own camera.
# Metrics: the contact force against 5 N (force_rmse_n) and the platform's
# horizontal distance to the target during contact (target_xy_error_rmse_m).
format: fpr-scenario/1
name: experiment2
description: contact with a 30 x 30 cm board at 5 N (paper, experiment II)
robot: ../robots/ls2n-fpr.yaml
duration_s: 30
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
start:
  position: [0, 0, 1.5]
target: [0.3, 0.1, 1.74]
tool: {height: 0.03}
boards:
  - {center: [0.3, 0.1, 1.75], half_size: [0.15, 0.15, 0.01], friction: 0.8}
operator: {gain: 1.0, integral_gain: 0.3, max_speed: 0.3, correct_z: false}
teleop:
  # Under the target (the operator's x/y), up at 0.1 m/s to 3 cm below the
  # board, slowly into contact (as a careful operator does: an impact shakes
  # the legs), then the force in two steps. A single 0 -> 5 N step makes
  # the legs sag by 5 degrees for 3 s while the observer follows (leg-angle
  # RMSE 1.55 instead of 1.35 degrees over the run, seed 1).
  - {from_s: 2, to_s: 8, v_H: [0.05, 0.0167, 0]}
  - {from_s: 9, to_s: 10.7, v_H: [0, 0, 0.1]}
  - {from_s: 10.7, to_s: 13, v_H: [0, 0, 0.03]}
  - {from_s: 13, to_s: 15, force_d: [0, 0, 2.5]}
  - {from_s: 15, to_s: 30, force_d: [0, 0, 5]}
contact_metrics: {force_n: 5, from_s: 16, to_s: 30}
