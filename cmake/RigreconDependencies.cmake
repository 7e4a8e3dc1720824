# Every third-party dependency, found once. All come from Debian 12 packages (tools/bootstrap installs them).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SuiteSparse REQUIRED COMPONENTS CHOLMOD SPQR)  # cmake/FindSuiteSparse.cmake
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(apriltag REQUIRED)
find_package(LCM REQUIRED)                                  # cmake/FindLCM.cmake
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Ceres REQUIRED)
find_package(Java COMPONENTS Development)
find_package(Python3 COMPONENTS Interpreter)
if(RIGRECON_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(RIGRECON_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(CheckIncludeFileCXX)
check_include_file_cxx(linux/videodev2.h RIGRECON_HAVE_VIDEODEV2)
if(NOT RIGRECON_HAVE_VIDEODEV2)
  message(FATAL_ERROR "linux/videodev2.h not found (package linux-libc-dev)")
endif()

# libapriltag's image helpers (image_u8_destroy, used with apriltag_to_image) live in libapriltag-utils.so,
# which the apriltag CMake config does not export as a target.
find_library(RIGRECON_APRILTAG_UTILS_LIBRARY NAMES apriltag-utils REQUIRED)
if(NOT TARGET apriltag::utils)
  add_library(apriltag::utils UNKNOWN IMPORTED)
  set_target_properties(apriltag::utils PROPERTIES IMPORTED_LOCATION "${RIGRECON_APRILTAG_UTILS_LIBRARY}"
    INTERFACE_LINK_LIBRARIES apriltag::apriltag)
endif()
