# rigrecon-export: results in the formats other tools read (Kalibr, OpenCV, ROS, COLMAP, PLY), through
# lib/camera's calibration writers.
if(NOT TARGET rigrecon_camera AND NOT EXISTS "${PROJECT_SOURCE_DIR}/lib/camera/CMakeLists.txt")
  return()
endif()
rigrecon_add_library(exporter
  SOURCES export_scene.cc writers.cc
  DEPS rigrecon::camera rigrecon::io rigrecon::common rigrecon::planar rigrecon::refplane Eigen3::Eigen nlohmann_json::nlohmann_json)
rigrecon_add_test(exporter_test SOURCES exporter_test.cc DEPS rigrecon::exporter yaml-cpp opencv_core)
