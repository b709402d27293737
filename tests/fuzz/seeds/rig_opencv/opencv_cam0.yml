%YAML:1.0
---
calibration_time: "2024-03-02 10:14:00"
image_width: 1640
image_height: 1232
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1100.5, 0., 820.25, 0., 1101.0, 616.75, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.05, 0.01, 0.001, -0.002, 0. ]
avg_reprojection_error: 0.31
