rigrecon_add_library(config SOURCES rig_config.cc DEPS rigrecon::common rigrecon::tagfamily PRIVATE_DEPS yaml-cpp)
rigrecon_add_test(config_test SOURCES rig_config_test.cc DEPS rigrecon::config)
