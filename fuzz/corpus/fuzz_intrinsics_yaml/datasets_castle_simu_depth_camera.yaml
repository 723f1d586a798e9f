image_width: 640
image_height: 480
camera_name: castle_simu_depth
camera_matrix:
  rows: 3
  cols: 3
  data: [700, 0, 319.5, 0, 700, 239.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [700, 0, 319.5, 0, 0, 700, 239.5, 0, 0, 0, 1, 0]
# Not part of ROS' format: metres per raw unit of this sensor's 16-bit depth images.
depth_scale_m_per_unit: 3.0518e-05
