image_width: 1280
image_height: 720
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [912.34173583984375, 0, 645.27911376953125, 0, 911.01593017578125, 363.48522949218750, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.12241, -0.25634, 0.00071, -0.00113, 0.11252]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [921.57562255859375, 0, 646.10754394531250, 0, 0, 920.03820800781250, 362.90408325195312, 0, 0, 0, 1, 0]
