if(RIGRECON_BUILD_BENCHMARKS AND RIGRECON_BUILD_TESTS)
  add_executable(reconstruct_replay_hour_bench replay_hour_bench.cc)
  target_link_libraries(reconstruct_replay_hour_bench PRIVATE rigrecon::build_options rigrecon::reconstruct_testing
                        rigrecon::reconstruct_solvers CLI11::CLI11)
  set_target_properties(reconstruct_replay_hour_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
if(RIGRECON_BUILD_BENCHMARKS AND RIGRECON_BUILD_TESTS)
  add_executable(reconstruct_live_feeder live_feeder.cc)
  target_link_libraries(reconstruct_live_feeder PRIVATE rigrecon::build_options rigrecon::reconstruct_testing
                        rigrecon::bus CLI11::CLI11)
  set_target_properties(reconstruct_live_feeder PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
if(RIGRECON_BUILD_BENCHMARKS AND RIGRECON_BUILD_TESTS)
  add_executable(reconstruct_clock_cost_bench clock_cost_bench.cc)
  target_link_libraries(reconstruct_clock_cost_bench PRIVATE rigrecon::build_options rigrecon::reconstruct_testing
                        rigrecon::reconstruct_solvers rigrecon::synth CLI11::CLI11)
  set_target_properties(reconstruct_clock_cost_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
if(RIGRECON_BUILD_TESTS)
  rigrecon_add_benchmark(reconstruct_window_prep_bench SOURCES window_prep_bench.cc
                         DEPS rigrecon::reconstruct_testing rigrecon::synth)
endif()
