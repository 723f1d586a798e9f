image_width: 640
image_height: 480
camera_name: depth_camera
camera_matrix:
  rows: 3
  cols: 3
  data: [ 571.26012,    0.     ,  319.18441,
            0.     ,  570.90339,  241.77005,
            0.     ,    0.     ,    1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.041273, -0.118532, 0.000614, -0.001207, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 1.,  0.,  0.,
          0.,  1.,  0.,
          0.,  0.,  1.]
projection_matrix:
  rows: 3
  cols: 4
  data: [ 574.02307,    0.     ,  318.59932,    0.     ,
            0.     ,  573.80761,  241.40118,    0.     ,
            0.     ,    0.     ,    1.     ,    0.     ]
