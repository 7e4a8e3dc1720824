rigrecon_add_library(io
  SOURCES json_util.cc observations.cc groundtruth.cc
  DEPS rigrecon::common rigrecon::camera Eigen3::Eigen nlohmann_json::nlohmann_json)
rigrecon_add_test(io_test SOURCES io_test.cc DEPS rigrecon::io)
rigrecon_add_test(io_observations_camera_test SOURCES observations_camera_test.cc DEPS rigrecon::io)
rigrecon_add_test(io_hostile_test SOURCES hostile_io_test.cc DEPS rigrecon::io)
