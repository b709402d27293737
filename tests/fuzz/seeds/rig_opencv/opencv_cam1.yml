%YAML:1.0
---
image_width: 1640
image_height: 1232
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1100., 0., 819.5, 0., 1100., 615.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.04, 0.008, 0., 0., 0. ]
# world -> camera: the camera's x (right) is world -x... a camera looking along world -y
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -1., 0., 0., 0., 0., -1., 0., -1., 0. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 0., -0.05 ]
