# rigrecon-reconstruct as a program: deterministic --replay through the CLI, and live over udpm with the
# recorder and the player in a private network namespace.
if(RIGRECON_BUILD_TESTS AND RIGRECON_BUILD_TOOLS)
  rigrecon_add_script_test(reconstruct_replay_cli_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/replay_cli_test.sh" $<TARGET_FILE:reconstruct_make_scene>
            $<TARGET_FILE:rigrecon-reconstruct> LABELS unit TIMEOUT 120)
  rigrecon_add_script_test(reconstruct_live_netns_test
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/live_netns_test.sh" $<TARGET_FILE:reconstruct_make_scene>
            $<TARGET_FILE:rigrecon-reconstruct> "${PROJECT_SOURCE_DIR}/tools" LABELS netns TIMEOUT 120)
endif()
rigrecon_add_test(reconstruct_real_solver_test SOURCES real_solver_test.cc
  DEPS rigrecon::reconstruct_testing rigrecon::reconstruct_solvers rigrecon::planar LABELS slow)
if(RIGRECON_BUILD_TESTS)
  # The table rig (perspective cameras from the rig YAML's intrinsics) through the service with the real solvers.
  rigrecon_add_test(reconstruct_perspective_service_test SOURCES perspective_service_test.cc
    DEPS rigrecon::reconstruct_testing rigrecon::reconstruct_solvers rigrecon::planar rigrecon::synth LABELS slow)
endif()
if(RIGRECON_BUILD_TESTS)
  # The table rig's reference-plane solves through the service: metric from the rig YAML's intrinsics and tag size.
  rigrecon_add_test(reconstruct_refplane_metric_service_test SOURCES refplane_metric_service_test.cc
    DEPS rigrecon::reconstruct_testing rigrecon::reconstruct_solvers rigrecon::synth)
endif()
