# Reproduction of Rother & Carlsson's Sec 6.1 synthetic experiments (docs/math.md §C.3, C.4). Not a Google
# Benchmark: a tool whose tables go into bench/RESULTS.md (## refplane).
if(RIGRECON_BUILD_BENCHMARKS)
  rigrecon_add_executable(refplane-paper SOURCES main.cc DEPS rigrecon::refplane CLI11::CLI11)
  set_target_properties(refplane-paper PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endif()
