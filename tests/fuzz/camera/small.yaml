image_width: 80
image_height: 60
camera_name: small-80x60
camera_matrix:
  rows: 3
  cols: 3
  data: [66.25, 0.0, 39.5, 0.0, 66.25, 29.5, 0.0, 0.0, 1.0]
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
  data: [66.25, 0.0, 39.5, 0.0, 0.0, 66.25, 29.5, 0.0, 0.0, 0.0, 1.0, 0.0]
