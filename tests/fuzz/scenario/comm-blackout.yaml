# Two seconds with no zeta at all (and no operator command): every
# decentralized agent runs its peers on the desired values (the
# non-communicating mode of Liu et al. 2021) and holds the operator's last
# reference with zero velocity, then recovers when the messages return. Run
# it with --controller centralized for the baseline whose link to the drones
# is cut by the same window: each autopilot holds its last setpoint.
format: fpr-scenario/1
name: comm-blackout
description: 2 s with no messages between the drones, mid-flight
robot: ../robots/ls2n-fpr.yaml
duration_s: 16
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
start:
  position: [0, 0, 1.5]
teleop:
  - {from_s: 3, to_s: 12, v_H: [0.1, 0, 0]}
faults:
  network: {latency_s: 0.01, blackouts: [{from_s: 6, to_s: 8}]}
