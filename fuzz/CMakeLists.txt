# libFuzzer harnesses (issue 14; SECURITY.md "Fuzzing"), built only in a clang tree configured with
# -DRIGRECON_FUZZ=ON (tools/fuzz makes build-fuzz/; the main trees use g++). Every rigrecon target of that tree
# is instrumented for libFuzzer's coverage and ASan + UBSan (cmake/RigreconHelpers.cmake); the harnesses link
# libFuzzer's main. ctest label `fuzz`: each harness for RIGRECON_FUZZ_SECONDS (30) from its seed corpus
# (written by make_seeds from real messages and files) and its committed regression inputs fuzz/corpus/<name>.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RIGRECON_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()
set(RIGRECON_FUZZ_SECONDS 30 CACHE STRING "seconds per harness in the ctest `fuzz` label")
set(fuzz_out "${PROJECT_BINARY_DIR}/fuzz")

add_executable(fuzz_make_seeds make_seeds.cc)
target_link_libraries(fuzz_make_seeds PRIVATE rigrecon::build_options rigrecon::bus rigrecon::io rigrecon::config
  rigrecon::camera
  LCM::lcm opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(fuzz_make_seeds PRIVATE "${PROJECT_SOURCE_DIR}/lib")
set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${fuzz_out}")

add_test(NAME fuzz_seeds COMMAND fuzz_make_seeds "${fuzz_out}/corpus" "${PROJECT_SOURCE_DIR}")
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_corpus LABELS fuzz)

# fuzz_harness(<name> DEPS ... [SOURCES extra.cc ...] [DICT file])
function(fuzz_harness name)
  cmake_parse_arguments(ARG "" "DICT" "DEPS;SOURCES" ${ARGN})
  add_executable(${name} ${name}.cc ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/lib")
  target_link_libraries(${name} PRIVATE rigrecon::build_options ${ARG_DEPS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${fuzz_out}")
  set(args -max_total_time=${RIGRECON_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1)
  if(ARG_DICT)
    list(APPEND args -dict=${CMAKE_CURRENT_SOURCE_DIR}/${ARG_DICT})
  endif()
  file(MAKE_DIRECTORY "${fuzz_out}/corpus/${name}")
  # New inputs go to the first (build-tree) corpus; the committed regression inputs are read only.
  set(corpora "${fuzz_out}/corpus/${name}")
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
    list(APPEND corpora "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
  endif()
  add_test(NAME ${name} COMMAND ${name} ${args} ${corpora})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED fuzz_corpus LABELS fuzz
    TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endfunction()

fuzz_harness(fuzz_bus DEPS rigrecon::bus)
fuzz_harness(fuzz_lcm_log DEPS rigrecon::bus)
fuzz_harness(fuzz_json DEPS rigrecon::io DICT json.dict)
fuzz_harness(fuzz_rig_yaml DEPS rigrecon::config DICT yaml.dict)
fuzz_harness(fuzz_image DEPS rigrecon::capture)
fuzz_harness(fuzz_calibration DEPS rigrecon::camera DICT yaml.dict)
# The result readers are compiled from their own sources with the enum names (planar_names.cc,
# refplane_names.cc): linking lib/planar and lib/refplane would build both solvers (Ceres, SuiteSparse) in the
# clang tree, several minutes of CI for code the readers never call.
fuzz_harness(fuzz_results DEPS rigrecon::io Eigen3::Eigen
  SOURCES ${PROJECT_SOURCE_DIR}/lib/planar/planar_result_io.cc ${PROJECT_SOURCE_DIR}/lib/planar/planar_names.cc
          ${PROJECT_SOURCE_DIR}/lib/refplane/refplane_result_io.cc ${PROJECT_SOURCE_DIR}/lib/refplane/refplane_names.cc
  DICT json.dict)
