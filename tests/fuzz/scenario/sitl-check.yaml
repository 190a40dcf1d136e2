# A short flight for checking the flight programs in SITL (fpr-sitl, and the
# ctest case that flies it): after the take-off from the launch stand, 3 s
# forward and up at 0.1 / 0.05 m/s, a hold, then fpr-sitl's landing. Each
# drone flies on its own camera, filter and zeta; the simulated operator
# watches the platform as in experiment I.
format: fpr-scenario/1
name: sitl-check
description: take-off, a short move forward and up, hold, land (SITL's check)
robot: ../robots/ls2n-fpr.yaml
duration_s: 8
metrics_from_s: 2
controller_mode: decentralized
estimation: {mode: vision, camera: ../cameras/rpi-v2-640x480.yaml}
start:
  position: [0, 0, 1.5]
operator: {gain: 1.0, integral_gain: 0.3, max_speed: 0.3}
teleop:
  - {from_s: 2, to_s: 5, v_H: [0.1, 0, 0.05]}
