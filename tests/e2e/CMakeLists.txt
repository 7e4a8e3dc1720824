# End-to-end run of the demo pipeline on the small preset (real-time playback: not under the sanitizers).
if(RIGRECON_BUILD_TESTS AND NOT RIGRECON_SANITIZE)
  rigrecon_add_script_test(demo_small_e2e_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/demo_small_test.sh" "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}"
    LABELS "e2e;netns;slow" TIMEOUT 600)
endif()
