# The reconstruction service (docs/architecture.md §1): one part per stage, Reconstructor wires them.
rigrecon_add_library(reconstruct
  SOURCES continuity.cc input_timeline.cc keyframes.cc sliding_window.cc solver_inputs.cc merge_policy.cc trajectory.cc
          solve_worker.cc solve_queue.cc messages.cc result_json.cc clock_estimator.cc clock_perspective.cc reconstructor.cc
          service.cc
          camera_gate.cc
  DEPS rigrecon::sync rigrecon::bus rigrecon::config rigrecon::io rigrecon::common rigrecon::lcmtypes rigrecon::linalg
       rigrecon::planar rigrecon::refplane rigrecon::timesync rigrecon::timesync_perspective Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)

# The real solvers (lib/planar, lib/refplane) behind the solvers.h seam.
rigrecon_add_library(reconstruct_solvers SOURCES real_solvers.cc
  DEPS rigrecon::reconstruct rigrecon::linalg rigrecon::planar rigrecon::refplane)

if(NOT RIGRECON_BUILD_TESTS)
  return()
endif()

# Test support (tests and benchmarks only): ground-truth scene, tag_frame_t streams and logs, an oracle planar solver.
rigrecon_add_library(reconstruct_testing
  SOURCES testing/synthetic_rig.cc testing/oracle_run.cc testing/observation_events.cc
  DEPS rigrecon::reconstruct rigrecon::io rigrecon::config rigrecon::lcmtypes LCM::lcm Eigen3::Eigen)

rigrecon_add_test(reconstruct_continuity_test SOURCES continuity_test.cc DEPS rigrecon::reconstruct_testing)
rigrecon_add_test(reconstructor_test SOURCES reconstructor_test.cc DEPS rigrecon::reconstruct_testing)
# One unit test per part of the service.
rigrecon_add_test(reconstruct_parts_test
  SOURCES sliding_window_test.cc solver_inputs_test.cc merge_policy_test.cc trajectory_test.cc solve_queue_test.cc
          messages_test.cc
  DEPS rigrecon::reconstruct_testing)
add_executable(reconstruct_make_scene testing/make_scene.cc)
target_link_libraries(reconstruct_make_scene PRIVATE rigrecon::build_options rigrecon::reconstruct_testing CLI11::CLI11)
set_target_properties(reconstruct_make_scene PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
rigrecon_add_test(reconstruct_camera_gate_test SOURCES camera_gate_test.cc DEPS rigrecon::reconstruct)
rigrecon_add_test(reconstruct_replay_damage_test SOURCES replay_damage_test.cc DEPS rigrecon::reconstruct_testing)
rigrecon_add_test(reconstruct_clock_estimator_test SOURCES clock_estimator_test.cc DEPS rigrecon::reconstruct_testing)
rigrecon_add_test(reconstruct_clock_service_test SOURCES clock_service_test.cc DEPS rigrecon::reconstruct_testing)
