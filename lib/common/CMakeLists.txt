rigrecon_add_library(common
  SOURCES check.cc time.cc percentiles.cc logging.cc
  DEPS spdlog::spdlog)
rigrecon_add_test(common_test SOURCES common_test.cc DEPS rigrecon::common)
