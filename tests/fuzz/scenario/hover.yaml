# Hover: the platform held at 1.5 m, level, legs at their nominal angle, from
# a start 5 cm and 3 cm off. Ground-truth feedback (the first targets:
# roll/pitch and leg-angle RMSE <= 1 degree). Format: docs/simulator.md.
format: fpr-scenario/1
name: hover
description: hold the nominal configuration for 30 s
robot: ../robots/ls2n-fpr.yaml
duration_s: 30
metrics_from_s: 2
start:
  position: [0, 0, 1.5]
  yaw_deg: 0
  offset: [0.05, 0, 0.03]
