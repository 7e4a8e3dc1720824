# cmake --install and cpack -G DEB: the package holds the programs, scripts, jar, Python types and systemd units
# with the installed paths; the units pass systemd-analyze verify; installed programs run.
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS AND NOT RIGRECON_SANITIZE)
  rigrecon_add_script_test(install_deb_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh" "${PROJECT_BINARY_DIR}" LABELS "slow" TIMEOUT 600)
endif()
