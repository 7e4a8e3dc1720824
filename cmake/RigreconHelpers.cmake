# Small helpers so every rigrecon target gets the same standard, warnings and sanitizers without global flags.

add_library(rigrecon_build_options INTERFACE)
add_library(rigrecon::build_options ALIAS rigrecon_build_options)
target_compile_features(rigrecon_build_options INTERFACE cxx_std_20)
target_compile_options(rigrecon_build_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>
  $<$<BOOL:${RIGRECON_WERROR}>:-Werror>)
if(RIGRECON_SANITIZE)
  # GCC 12 reports -Wmaybe-uninitialized false positives inside libstdc++ (std::regex, std::function) when
  # AddressSanitizer instruments the code (its documentation warns of this), so that one warning is off here.
  target_compile_options(rigrecon_build_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  target_link_options(rigrecon_build_options INTERFACE -fsanitize=address,undefined)
  # One Eigen allocator in the whole program. Eigen picks it per translation unit: under GCC's
  # __SANITIZE_ADDRESS__ its handmade aligned malloc (the real pointer stored in front of the block), otherwise
  # glibc's malloc, 16-byte aligned on x86-64. Debian's Ceres is linked statically (CeresTargets names
  # libceres.a), uninstrumented, and instantiates the same Eigen templates (JacobiSVD<MatrixXd>::allocate, ...)
  # with glibc's malloc; the linker keeps one copy of each, so without this a matrix allocated by Ceres' copy was
  # freed by ours (perspective_offsets_test died in handmade_aligned_free inside BDCSVD::divide). ASan's malloc is
  # 16-byte aligned too (the uninstrumented Ceres code relies on that already).
  target_compile_definitions(rigrecon_build_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

if(RIGRECON_FUZZ)
  # The fuzz tree (fuzz/CMakeLists.txt): libFuzzer coverage on every rigrecon target, ASan + UBSan; the
  # harnesses add -fsanitize=fuzzer at link time.
  target_compile_options(rigrecon_build_options INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g)
  target_link_options(rigrecon_build_options INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(rigrecon_build_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)  # as above
endif()

# rigrecon_add_library(<module> SOURCES ... [HEADERS_DIR dir] [DEPS ...] [PRIVATE_DEPS ...])
# Defines target rigrecon_<module> with alias rigrecon::<module>; public include root is lib/ (so headers are
# included as "planar/planar_solver.h").
function(rigrecon_add_library module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target rigrecon_${module})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC "${PROJECT_SOURCE_DIR}/lib")
    target_link_libraries(${target} PUBLIC rigrecon::build_options ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${PROJECT_SOURCE_DIR}/lib")
    target_link_libraries(${target} INTERFACE rigrecon::build_options ${ARG_DEPS})
  endif()
  add_library(rigrecon::${module} ALIAS ${target})
endfunction()

# rigrecon_add_executable(<name> SOURCES ... [DEPS ...]) -> build/bin/<name>
function(rigrecon_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE rigrecon::build_options ${ARG_DEPS})
endfunction()

# rigrecon_add_test(<name> SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s] [ARGS ...])
# One ctest entry per GoogleTest binary (gtest_main reseeds nothing: tests seed their own generators).
# Labels: "unit" by default; "slow" for suites that take more than a few seconds, "netns" for tests that need
# a private network namespace (root or unprivileged user namespaces), "e2e" for whole-pipeline runs.
function(rigrecon_add_test name)
  if(NOT RIGRECON_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS;ARGS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE rigrecon::build_options GTest::gtest GTest::gmock GTest::gtest_main ${ARG_DEPS})
  target_compile_definitions(${name} PRIVATE
    RIGRECON_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RIGRECON_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  add_test(NAME ${name} COMMAND ${name} ${ARG_ARGS})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "RIGRECON_SOURCE_DIR=${PROJECT_SOURCE_DIR};RIGRECON_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()

# rigrecon_add_script_test(<name> COMMAND ... [LABELS ...] [TIMEOUT s]): a test driven by a shell script.
function(rigrecon_add_script_test name)
  if(NOT RIGRECON_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
  add_test(NAME ${name} COMMAND ${ARG_COMMAND})
  if(NOT ARG_LABELS)
    set(ARG_LABELS integration)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
    ENVIRONMENT "RIGRECON_SOURCE_DIR=${PROJECT_SOURCE_DIR};RIGRECON_BINARY_DIR=${PROJECT_BINARY_DIR};RIGRECON_BIN=${PROJECT_BINARY_DIR}/bin")
endfunction()

# rigrecon_add_benchmark(<name> SOURCES ... [DEPS ...]) -> build/bench/<name>
function(rigrecon_add_benchmark name)
  if(NOT RIGRECON_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE rigrecon::build_options benchmark::benchmark ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bench")
endfunction()
