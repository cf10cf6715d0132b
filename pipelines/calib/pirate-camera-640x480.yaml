%YAML:1.0
---
# The default camera of laserscenesrc scene=pipe / scene=plane (gst-laser3d), in the OpenCV
# calibration-sample format. 002 Table I: f_c = 375.5 px at 640x480 (002 calibrates at 1280x960
# and divides the camera matrix by 2); principal point near the centre; a webcam's barrel
# distortion k1 k2 p1 p2 k3 (monotonic over the whole image). Equal to laser3d::pirate_camera().
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 375.5, 0., 321.8, 0., 375.5, 241.3, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.24, 0.06, 0.0005, -0.0004, 0. ]
fisheye_model: 0
