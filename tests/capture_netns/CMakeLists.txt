# Multi-process capture test over udpm inside a private network namespace (tests/netns/netns.sh).
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS)
  add_executable(capture_netns_helper capture_netns_helper.cc)
  target_link_libraries(capture_netns_helper PRIVATE rigrecon::build_options rigrecon::bus rigrecon::capture
    rigrecon_capture_test_support)
  set_target_properties(capture_netns_helper PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  rigrecon_add_script_test(capture_netns_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/capture_netns_test.sh" $<TARGET_FILE:capture_netns_helper>
            $<TARGET_FILE:rigrecon-capture>
    LABELS netns TIMEOUT 120)
endif()
