# Capture daemon tests. Support code shared with tests/fake_v4l2: test scenes with tags at known corners,
# running the real binary as a child process.
if(NOT RIGRECON_BUILD_TESTS)
  return()
endif()
add_library(rigrecon_capture_test_support STATIC tag_scene.cc subprocess.cc)
target_include_directories(rigrecon_capture_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(rigrecon_capture_test_support PRIVATE RIGRECON_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(rigrecon_capture_test_support PUBLIC rigrecon::build_options rigrecon::common LCM::lcm
  apriltag::apriltag apriltag::utils opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)

rigrecon_add_test(capture_daemon_test SOURCES capture_daemon_test.cc
  DEPS rigrecon::capture rigrecon_capture_test_support)
rigrecon_add_test(capture_cli_test SOURCES capture_cli_test.cc DEPS rigrecon_capture_test_support)
add_dependencies(capture_cli_test rigrecon-capture)
# Issue 14: hostile images and detector settings (items 1, 2, 3, 12).
find_package(ZLIB REQUIRED)
rigrecon_add_test(capture_hostile_image_test SOURCES hostile_image_test.cc
  DEPS rigrecon::capture rigrecon_capture_test_support ZLIB::ZLIB)
