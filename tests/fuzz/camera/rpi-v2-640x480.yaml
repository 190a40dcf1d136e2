# Raspberry Pi Camera Module v2 (Sony IMX219, 3.04 mm lens) at 640x480, full
# 4:3 field of view (sensor binned to 1640x1232, then scaled by 2.5625).
# NOMINAL values, not a calibration: fx = fy = 3.04 mm / (1.12 um * 5.125) = 530 px
# (62.2 degree horizontal field of view), principal point at the image centre
# in the pixel-centre convention ((W - 1) / 2, (H - 1) / 2), and distortion of
# the magnitude typical of this lens. Calibrate your own camera
# (fpr-calibrate intrinsics) before flying.
image_width: 640
image_height: 480
camera_name: rpi-v2-640x480-nominal
camera_matrix:
  rows: 3
  cols: 3
  data: [530.0, 0.0, 319.5, 0.0, 530.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.17, -0.35, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [530.0, 0.0, 319.5, 0.0, 0.0, 530.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
