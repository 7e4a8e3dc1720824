rigrecon_add_library(capture
  SOURCES tag_detector.cc image_decode.cc image_probe.cc frame_source.cc file_sources.cc v4l2_source.cc signal_pipe.cc
          capture_daemon.cc capture_cli.cc
  DEPS rigrecon::common rigrecon::lcmtypes rigrecon::bus rigrecon::config rigrecon::io rigrecon::tagfamily apriltag::apriltag apriltag::utils
       opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio nlohmann_json::nlohmann_json CLI11::CLI11)
rigrecon_add_test(capture_shift_utime_test SOURCES shift_utime_test.cc DEPS rigrecon::capture)
