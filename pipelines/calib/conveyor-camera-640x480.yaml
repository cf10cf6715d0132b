%YAML:1.0
---
# The default camera of laserscenesrc scene=conveyor / scene=plane plane-laser=line
# (gst-laser3d): a webcam over the conveyor of 000, f = 560 px at 640x480, mild barrel
# distortion. Equal to laser3d::conveyor_camera().
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 560., 0., 318.6, 0., 560., 242.2, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.12, 0.03, -0.0003, 0.0002, 0. ]
fisheye_model: 0
