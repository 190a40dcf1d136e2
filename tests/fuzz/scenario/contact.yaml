# Contact: the platform rises under a board 20 cm above it and pushes it with
# 5 N along its normal (z_P), as in the paper's contact-based inspection. The
# position stiffness along z is zero (velocity-level impedance, as the
# decentralized controller has it), so the wrench tracking alone sets the
# force (eq. 10: eps_tau = 0 in steady contact). Target: force RMSE <= 0.2 N.
format: fpr-scenario/1
name: contact
description: push a board above the platform with 5 N
robot: ../robots/ls2n-fpr.yaml
duration_s: 20
metrics_from_s: 1
start:
  position: [0, 0, 1.5]
tool: {height: 0.03}
boards:
  - {center: [0, 0, 1.74], half_size: [0.5, 0.5, 0.01], friction: 0.8}
controller:
  impedance:
    position: {stiffness: [25, 25, 0]}
teleop:
  # Up at 0.1 m/s until the tool is near the board, then the desired force.
  - {from_s: 1, to_s: 3, v_H: [0, 0, 0.1]}
  - {from_s: 3, to_s: 20, force_d: [0, 0, 5]}
contact_metrics: {force_n: 5, from_s: 8, to_s: 20}
