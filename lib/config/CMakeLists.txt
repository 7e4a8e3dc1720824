rigrecon_add_library(config SOURCES rig_config.cc DEPS rigrecon::common rigrecon::camera PRIVATE_DEPS yaml-cpp)
rigrecon_add_test(config_test SOURCES rig_config_test.cc DEPS rigrecon::config)
rigrecon_add_test(config_intrinsics_test SOURCES rig_intrinsics_test.cc DEPS rigrecon::config)
