rigrecon_add_library(synth
  SOURCES scene.cc tag_family.cc render.cc render_lens.cc rig_writer.cc
  DEPS rigrecon::common rigrecon::camera rigrecon::io rigrecon::tagfamily Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio apriltag::apriltag apriltag::utils)

if(RIGRECON_BUILD_TESTS)
  add_library(rigrecon_synth_test_util STATIC test_util.cc)
  target_link_libraries(rigrecon_synth_test_util PUBLIC rigrecon::synth PRIVATE apriltag::apriltag)
  # The pixel-convention pin runs with the unit tests; the decimate-1, wide-lens and table-rig lens-distortion
  # variants are labelled slow.
  rigrecon_add_test(synth_render_accuracy_test SOURCES render_accuracy_test.cc
    DEPS rigrecon::synth rigrecon_synth_test_util opencv_imgproc opencv_imgcodecs
    ARGS --gtest_filter=-*Decimate1:*WideLens*:*ThroughLens*)
  add_test(NAME synth_render_accuracy_slow_test COMMAND synth_render_accuracy_test
    --gtest_filter=*Decimate1:*WideLens*:*ThroughLens*)
  set_tests_properties(synth_render_accuracy_slow_test PROPERTIES LABELS slow TIMEOUT 300)
endif()
if(RIGRECON_BUILD_TESTS)
  rigrecon_add_test(synth_rig_writer_test SOURCES rig_writer_test.cc
    DEPS rigrecon::synth rigrecon_synth_test_util opencv_imgcodecs opencv_imgproc opencv_videoio yaml-cpp)
endif()
if(RIGRECON_BUILD_TESTS)
  rigrecon_add_test(synth_lens_output_test SOURCES lens_output_test.cc DEPS rigrecon::synth rigrecon::config)
endif()
