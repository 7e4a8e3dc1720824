# rigrecon: AprilTag tracking with static cameras and closed-form planar / reference-plane reconstruction.
cmake_minimum_required(VERSION 3.22)
project(rigrecon VERSION 0.1.0 LANGUAGES C CXX)

option(RIGRECON_WERROR "Treat compiler warnings as errors" OFF)
option(RIGRECON_SANITIZE "Instrument every rigrecon target with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIGRECON_BUILD_TESTS "Build the unit and integration tests" ON)
option(RIGRECON_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(RIGRECON_FUZZ "libFuzzer harnesses in fuzz/ (a clang tree: every target instrumented, ASan+UBSan)" OFF)
option(RIGRECON_BUILD_TOOLS "Build services and tools (off for a tests-only sanitizer tree still builds what tests run)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache, when installed, makes rebuilds and parallel checkouts cheap. The launcher rewrites paths below the
# source tree relative to the build directory, so two checkouts of the same commit share cache entries.
option(RIGRECON_CCACHE "Compile through ccache when it is installed" ON)
find_program(RIGRECON_CCACHE_PROGRAM ccache)
if(RIGRECON_CCACHE AND RIGRECON_CCACHE_PROGRAM)
  set(launcher "${CMAKE_COMMAND}" -E env "CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}" CCACHE_NOHASHDIR=1
      "${RIGRECON_CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER ${launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${launcher})
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(RigreconDependencies)
include(RigreconHelpers)
include(RigreconLcm)

if(RIGRECON_BUILD_TESTS OR RIGRECON_FUZZ)
  enable_testing()
endif()

# Message types first (code generation), then every module. Modules find each other by target name, so the
# order of the subdirectories below does not matter; each folder with a CMakeLists.txt is one module.
add_subdirectory(lcmtypes)
foreach(group lib services tools tests bench)
  file(GLOB children LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/${group}/*")
  list(SORT children)
  foreach(child IN LISTS children)
    if(IS_DIRECTORY "${child}" AND EXISTS "${child}/CMakeLists.txt")
      add_subdirectory("${child}")
    endif()
  endforeach()
endforeach()

# What tools/demo runs, and only that: `cmake --build build --target demo_programs` builds no test and no
# benchmark (tools/test builds those).
if(RIGRECON_BUILD_TOOLS)
  add_custom_target(demo_programs)
  add_dependencies(demo_programs rigrecon-synth rigrecon-capture rigrecon-reconstruct rigrecon-logstat rigrecon-eval
                   rigrecon-plot rigrecon-import)
endif()
include(RigreconInstall)   # install() rules and the Debian package (cpack -G DEB), after every target
if(RIGRECON_FUZZ)
  add_subdirectory(fuzz)
endif()
