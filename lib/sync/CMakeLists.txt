rigrecon_add_library(sync
  SOURCES frame_synchronizer.cc
  DEPS rigrecon::common rigrecon::lcmtypes Eigen3::Eigen)
rigrecon_add_test(sync_test SOURCES frame_synchronizer_test.cc DEPS rigrecon::sync)
rigrecon_add_test(sync_hostile_test SOURCES hostile_sync_test.cc DEPS rigrecon::sync)
