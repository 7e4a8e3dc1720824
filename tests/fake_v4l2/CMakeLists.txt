# The fake V4L2 device (LD_PRELOAD interposer) and the tests that run the real rigrecon-capture binary on it.
# Not instrumented: an LD_PRELOAD library and ASan do not mix, so these tests are labelled nosan.
add_library(rigrecon_fake_v4l2 MODULE fake_v4l2.cc)
target_compile_features(rigrecon_fake_v4l2 PRIVATE cxx_std_20)
target_compile_options(rigrecon_fake_v4l2 PRIVATE -Wall -Wextra $<$<BOOL:${RIGRECON_WERROR}>:-Werror>)
target_link_libraries(rigrecon_fake_v4l2 PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(rigrecon_fake_v4l2 PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib")
rigrecon_add_test(fake_v4l2_test SOURCES fake_v4l2_test.cc DEPS rigrecon_capture_test_support rigrecon::capture rigrecon::lcmtypes
  LABELS nosan slow TIMEOUT 300)
if(RIGRECON_BUILD_TESTS)
  add_dependencies(fake_v4l2_test rigrecon_fake_v4l2 rigrecon-capture)
  target_compile_definitions(fake_v4l2_test PRIVATE RIGRECON_BINARY_DIR="${PROJECT_BINARY_DIR}")
endif()
