# One command-line convention for every program (build/bin) and script (tools/): README "Programs".
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS)
  rigrecon_add_script_test(cli_convention_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/cli_convention_test.sh" "${PROJECT_SOURCE_DIR}" "${PROJECT_BINARY_DIR}/bin"
    LABELS unit TIMEOUT 300)
endif()
