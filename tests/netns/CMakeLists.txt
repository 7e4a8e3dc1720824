# Multi-process tests over udpm, each inside a private network namespace that the test script makes itself.
if(RIGRECON_BUILD_TESTS)
  add_executable(bus_peer bus_peer.cc)
  target_link_libraries(bus_peer PRIVATE rigrecon::build_options rigrecon::bus)
  set_target_properties(bus_peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  rigrecon_add_script_test(netns_bus_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/netns_bus_test.sh" $<TARGET_FILE:bus_peer> LABELS netns TIMEOUT 120)
endif()
