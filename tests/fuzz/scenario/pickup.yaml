# Pickup: the platform flies 30 cm to a 0.4 kg load hanging at the target and
# picks it up; the observer's vertical force must settle at the load's weight
# (-3.92 N on the platform). Target: within 0.2 N 2 s after the pickup.
format: fpr-scenario/1
name: pickup
description: approach the target and pick up a 0.4 kg load
robot: ../robots/ls2n-fpr.yaml
duration_s: 15
metrics_from_s: 1
start:
  position: [0, 0, 1.5]
load: {target: [0.3, 0, 1.5], mass: 0.4, pickup_radius: 0.05, settle_s: 2}
teleop:
  - {from_s: 1, to_s: 4, v_H: [0.1, 0, 0]}
