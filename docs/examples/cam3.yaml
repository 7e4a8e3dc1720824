%YAML:1.0
---
# Example OpenCV calibration of a 1280x720 webcam (what cv::calibrateCamera + cv::FileStorage write; OpenCV's
# pixel convention: rigrecon adds 0.5 to cx, cy, docs/formats.md "Calibration files"). Replace with your own.
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 933.0, 0.0, 639.5, 0.0, 933.0, 359.5, 0.0, 0.0, 1.0 ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.12, 0.08, 0.0, 0.0, -0.02 ]
