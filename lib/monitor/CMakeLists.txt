rigrecon_add_library(monitor SOURCES log_summary.cc DEPS rigrecon::bus PRIVATE_DEPS rigrecon::io nlohmann_json::nlohmann_json)
rigrecon_add_test(monitor_test SOURCES log_summary_test.cc DEPS rigrecon::monitor)
rigrecon_add_test(monitor_hostile_log_test SOURCES hostile_log_test.cc DEPS rigrecon::monitor LCM::lcm)
