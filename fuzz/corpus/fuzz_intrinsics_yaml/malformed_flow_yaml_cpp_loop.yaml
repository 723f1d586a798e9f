{
  "image_width": 640,
  "émage_height": 480,
  "camera_matrixd", "data": [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]},
  "distortion_coeffici39.5, 0.0, 0._id": "opencv-matrix", o"wrs": 1, "cols": 5, "dt": "dd, "data": [0.1, -0.2, 0.0, 0.0, 0.0]}
}
