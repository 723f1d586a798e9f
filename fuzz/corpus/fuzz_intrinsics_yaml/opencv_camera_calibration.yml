%YAML:1.0
---
calibration_time: "Tue 14 May 2024 03:12:45 PM CEST"
nr_of_frames: 12
image_width: 640
image_height: 480
board_width: 9
board_height: 6
square_size: 25.
# flags: +fix_k4 +fix_k5
flags: 6144
fisheye_model: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.1832467937469482e+02, 0., 3.2197357177734375e+02, 0.,
       6.1771514892578125e+02, 2.4239944458007812e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 1.1826340518295765e-01, -2.4911063271951933e-01,
       -1.2107335090306075e-03, 6.8740467436872617e-04,
       1.0317229938507080e-01 ]
avg_reprojection_error: 2.8611428141593933e-01
per_view_reprojection_errors: !!opencv-matrix
   rows: 12
   cols: 1
   dt: f
   data: [ 2.91837931e-01, 2.70414293e-01, 3.14209402e-01,
       2.57063150e-01, 2.89962441e-01, 3.05516541e-01, 2.66140580e-01,
       2.98730254e-01, 2.74921417e-01, 2.95301199e-01, 2.79544562e-01,
       2.88019806e-01 ]
# a set of 6-tuples (rotation vector + translation vector) for each view
extrinsic_parameters: !!opencv-matrix
   rows: 2
   cols: 6
   dt: d
   data: [ -1.2634583379916135e-01, 2.3102810471234718e-01,
       1.5538265934110234e+00, 1.1242086957604531e+02,
       -6.5401316207729316e+01, 4.1872314185470294e+02,
       1.3418262417316589e-01, -2.2017811207426301e-01,
       -1.5601127719230543e+00, -9.8144561294006934e+01,
       7.2033981384230587e+01, 4.3577617632865641e+02 ]
image_points: !!opencv-matrix
   rows: 1
   cols: 3
   dt: "2f"
   data: [ 4.10232697e+02, 1.28364929e+02, 4.38101654e+02,
       1.29877563e+02, 4.66274170e+02, 1.31382339e+02 ]
