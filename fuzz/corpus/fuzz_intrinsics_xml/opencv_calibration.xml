<?xml version="1.0"?>
<opencv_storage>
<calibration_time>"Tue May 14 15:20:11 2024"</calibration_time>
<nframes>10</nframes>
<image_width>1280</image_width>
<image_height>720</image_height>
<board_width>9</board_width>
<board_height>6</board_height>
<square_size>2.50000000e+01</square_size>
<flags>0</flags>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    9.2041836547851562e+02 0. 6.4036541748046875e+02 0.
    9.1944622802734375e+02 3.6173648071289062e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    1.4571305364370346e-01 -4.7521743178367615e-01
    -8.1628764746710658e-04 1.2071429099887609e-03
    4.1730180382728577e-01</data></distortion_coefficients>
<avg_reprojection_error>3.1794862112840003e-01</avg_reprojection_error>
<per_view_reprojection_errors type_id="opencv-matrix">
  <rows>10</rows>
  <cols>1</cols>
  <dt>f</dt>
  <data>
    3.08741033e-01 3.27616960e-01 2.99413204e-01 3.35100710e-01
    3.14093798e-01 3.20884377e-01 3.03411454e-01 3.30129951e-01
    3.11582059e-01 3.25903893e-01</data></per_view_reprojection_errors>
<!-- a set of 6-tuples (rotation vector + translation vector) for each view -->
<extrinsic_parameters type_id="opencv-matrix">
  <rows>1</rows>
  <cols>6</cols>
  <dt>d</dt>
  <data>
    -2.1830149352468498e-01 1.4522394539278401e-01 1.5822131586074829e+00
    1.0327113342285156e+02 -7.8450820922851562e+01 5.2311657714843750e+02</data></extrinsic_parameters>
</opencv_storage>
