# Does the noise-aware status (docs/math.md §B.11) track accuracy? Many noise seeds on the paper's CIR and TRA
# set-ups and on random scenes; the confusion table goes into bench/RESULTS.md (## refplane).
if(RIGRECON_BUILD_BENCHMARKS)
  rigrecon_add_executable(refplane-status SOURCES main.cc DEPS rigrecon::refplane CLI11::CLI11)
  set_target_properties(refplane-status PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
