# Drone 0 on a Raspberry Pi 4 beside a PX4 autopilot (TELEM2 on the Pi's
# UART), with the Pi camera v2 through libcamera. Copy it per drone, then
# change `drone`, the extrinsics (your fpr-calibrate handeye result), the
# camera calibration (your fpr-calibrate intrinsics result) and the key.
# docs/flight.md walks through it.
format: fpr-drone/1
drone: 0
robot: ../robots/ls2n-fpr.yaml
camera:
  calibration: ../cameras/rpi-v2-640x480.yaml    # replace by your calibration
  source: "gst:libcamerasrc ! video/x-raw,width=640,height=480,framerate=20/1 ! videoconvert ! video/x-raw,format=GRAY8 ! appsink drop=true max-buffers=1"
  rate_hz: 20
  latency_s: 0.03                                # mid-exposure to arrival (measure yours, docs/flight.md)
extrinsics: ../extrinsics/ls2n-nominal-drone0.yaml   # replace by your hand-eye calibration
autopilot:
  url: "serial:///dev/ttyAMA0:921600"
  sysid: 1
  signing_key: null                              # or a 32-byte key file, chmod 600 (docs/flight.md)
network:
  domain: 0
  security: ../keys                              # the key set of fpr-keys init --out data/keys (docs/security.md); off: none
limits:
  max_tilt_deg: 35
  operator_land_after_s: 5.0
log:
  images_every: 10                               # every 10th frame's image in the flight log; 0: none
