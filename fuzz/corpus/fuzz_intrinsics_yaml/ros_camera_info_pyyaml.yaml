camera_matrix:
  cols: 3
  data:
  - 385.0913391113281
  - 0.0
  - 321.3558044433594
  - 0.0
  - 385.0913391113281
  - 237.2817840576172
  - 0.0
  - 0.0
  - 1.0
  rows: 3
camera_name: camera_depth
distortion_coefficients:
  cols: 5
  data:
  - 0.0021
  - -0.0158
  - 0.00037
  - -0.00042
  - 0.0
  rows: 1
distortion_model: plumb_bob
image_height: 480
image_width: 640
projection_matrix:
  cols: 4
  data:
  - 385.0913391113281
  - 0.0
  - 321.3558044433594
  - 0.0
  - 0.0
  - 385.0913391113281
  - 237.2817840576172
  - 0.0
  - 0.0
  - 0.0
  - 1.0
  - 0.0
  rows: 3
rectification_matrix:
  cols: 3
  data:
  - 1.0
  - 0.0
  - 0.0
  - 0.0
  - 1.0
  - 0.0
  - 0.0
  - 0.0
  - 1.0
  rows: 3
