# Camera intrinsics: pinhole K + lens distortion (radtan, equidistant), project / unproject / Jacobians, and the
# calibration-file readers and writers (OpenCV, ROS camera_info, Kalibr camchain). docs/formats.md.
rigrecon_add_library(camera
  SOURCES camera_model.cc calibration_io.cc
  DEPS rigrecon::common Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres yaml-cpp)
rigrecon_add_test(camera_model_test SOURCES camera_model_test.cc DEPS rigrecon::camera Ceres::ceres opencv_core opencv_calib3d)
rigrecon_add_test(camera_calibration_io_test SOURCES calibration_io_test.cc DEPS rigrecon::camera opencv_core)
