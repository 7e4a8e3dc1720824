rigrecon_add_library(reconstruct
  SOURCES continuity.cc keyframes.cc reconstructor.cc service.cc
  DEPS rigrecon::sync rigrecon::bus rigrecon::config rigrecon::io rigrecon::common rigrecon::lcmtypes Eigen3::Eigen
       nlohmann_json::nlohmann_json)

# Test support: ground-truth scene, tag_frame_t streams and logs, an oracle planar solver.
rigrecon_add_library(reconstruct_testing
  SOURCES testing/synthetic_rig.cc
  DEPS rigrecon::reconstruct rigrecon::io rigrecon::config rigrecon::lcmtypes LCM::lcm Eigen3::Eigen)

rigrecon_add_test(reconstruct_continuity_test SOURCES continuity_test.cc DEPS rigrecon::reconstruct_testing)
rigrecon_add_test(reconstructor_test SOURCES reconstructor_test.cc DEPS rigrecon::reconstruct_testing)
