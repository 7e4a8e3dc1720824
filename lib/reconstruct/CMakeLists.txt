rigrecon_add_library(reconstruct
  SOURCES continuity.cc keyframes.cc reconstructor.cc service.cc solve_worker.cc
  DEPS rigrecon::sync rigrecon::bus rigrecon::config rigrecon::io rigrecon::common rigrecon::lcmtypes rigrecon::linalg
       Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)

# The real solvers, when their libraries are in the tree (they are added after this folder, so test the sources).
rigrecon_add_library(reconstruct_solvers SOURCES real_solvers.cc DEPS rigrecon::reconstruct rigrecon::linalg)
foreach(solver planar refplane)
  string(TOUPPER ${solver} upper)
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/${solver}/CMakeLists.txt")
    target_link_libraries(rigrecon_reconstruct_solvers PUBLIC rigrecon::${solver})
    target_compile_definitions(rigrecon_reconstruct_solvers PRIVATE RIGRECON_HAVE_${upper}=1)
  else()
    target_compile_definitions(rigrecon_reconstruct_solvers PRIVATE RIGRECON_HAVE_${upper}=0)
  endif()
endforeach()

# Test support: ground-truth scene, tag_frame_t streams and logs, an oracle planar solver.
rigrecon_add_library(reconstruct_testing
  SOURCES testing/synthetic_rig.cc
  DEPS rigrecon::reconstruct rigrecon::io rigrecon::config rigrecon::lcmtypes LCM::lcm Eigen3::Eigen)

rigrecon_add_test(reconstruct_continuity_test SOURCES continuity_test.cc DEPS rigrecon::reconstruct_testing)
rigrecon_add_test(reconstructor_test SOURCES reconstructor_test.cc DEPS rigrecon::reconstruct_testing)
if(RIGRECON_BUILD_TESTS)
  add_executable(reconstruct_make_scene testing/make_scene.cc)
  target_link_libraries(reconstruct_make_scene PRIVATE rigrecon::build_options rigrecon::reconstruct_testing CLI11::CLI11)
  set_target_properties(reconstruct_make_scene PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
endif()

# Per-camera residual gating for the merge (issue 14 item 9), a separate library for the lead to wire in.
rigrecon_add_library(reconstruct_gate SOURCES camera_gate.cc DEPS rigrecon::reconstruct rigrecon::io Eigen3::Eigen)
rigrecon_add_test(reconstruct_camera_gate_test SOURCES camera_gate_test.cc DEPS rigrecon::reconstruct_gate)
rigrecon_add_test(reconstruct_replay_damage_test SOURCES replay_damage_test.cc DEPS rigrecon::reconstruct_testing)
