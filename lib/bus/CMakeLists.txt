rigrecon_add_library(bus
  SOURCES reject_reason.cc safe_decode.cc channels.cc router.cc bus.cc tag_frame_validator.cc log_reader.cc udp_drops.cc
  DEPS rigrecon::common rigrecon::lcmtypes LCM::lcm)
# The generated layout table (build/lcmtypes/cpp/rigrecon_lcm_layouts.h) includes bus/lcm_layout.h.
add_dependencies(rigrecon_bus rigrecon_lcmtypes_cpp_gen)

rigrecon_add_test(bus_test SOURCES bus_test.cc DEPS rigrecon::bus)
rigrecon_add_test(bus_bomb_test SOURCES bus_bomb_test.cc DEPS rigrecon::bus LABELS unit nosan)
rigrecon_add_test(bus_udp_drops_test SOURCES udp_drops_test.cc DEPS rigrecon::bus)
rigrecon_add_test(bus_hostile_frame_test SOURCES hostile_frame_test.cc DEPS rigrecon::bus)
