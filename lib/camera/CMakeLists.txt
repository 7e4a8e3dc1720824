# Camera intrinsics: pinhole K + lens distortion (radtan, equidistant), project / unproject / Jacobians, and the
# calibration-file readers and writers (OpenCV, ROS camera_info, Kalibr camchain). docs/formats.md.
rigrecon_add_library(camera
  SOURCES camera_model.cc
  DEPS Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
rigrecon_add_test(camera_model_test SOURCES camera_model_test.cc DEPS rigrecon::camera opencv_core opencv_calib3d)
