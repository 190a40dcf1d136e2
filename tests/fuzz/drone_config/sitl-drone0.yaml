# Drone 0 of the LS2N robot in software-in-the-loop (fpr-sitl, or a PX4 SITL
# instance 0 with its camera on DDS). Format: docs/formats.md (fpr-drone/1);
# the procedure: docs/flight.md. Paths are relative to this file.
format: fpr-drone/1
drone: 0                                  # this quadrotor's leg index in the robot file
robot: ../robots/ls2n-fpr.yaml
camera:
  calibration: ../cameras/rpi-v2-640x480.yaml
  source: "dds:/fpr/drone0/camera"       # <topic>/image_raw, sensor_msgs/Image
  rate_hz: 20
extrinsics: ../extrinsics/ls2n-nominal-drone0.yaml   # X_BC and X_PM (fpr-calibrate handeye)
autopilot:
  url: "udp://:14540"                     # PX4 SITL instance 0's offboard port
  sysid: 1                              # its MAV_SYS_ID
  signing_key: null
network:
  domain: 0                               # CYCLONEDDS_URI still applies
  security: off                           # a simulation on one machine: no DDS Security (fpr-sitl)
