cam0:
  camera_model: pinhole
  intrinsics: [461.6, 460.3, 366.2, 249.1]
  distortion_model: radtan
  distortion_coeffs: [-0.27, 0.067, 0.00019, 0.0000196]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.0, 0.0, -1.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [1.0, 0.0, 0.0, -0.1]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  intrinsics: [300.0, 300.0, 375.5, 239.5]
  distortion_model: equidistant
  distortion_coeffs: [0.02, -0.01, 0.003, -0.0005]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
