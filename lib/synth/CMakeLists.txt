rigrecon_add_library(synth
  SOURCES scene.cc tag_family.cc render.cc rig_writer.cc
  DEPS rigrecon::common rigrecon::io Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio apriltag::apriltag apriltag::utils)

if(RIGRECON_BUILD_TESTS)
  add_library(rigrecon_synth_test_util STATIC test_util.cc)
  target_link_libraries(rigrecon_synth_test_util PUBLIC rigrecon::synth PRIVATE apriltag::apriltag)
  rigrecon_add_test(synth_render_accuracy_test SOURCES render_accuracy_test.cc
    DEPS rigrecon::synth rigrecon_synth_test_util opencv_imgproc opencv_imgcodecs)
endif()
