rigrecon_add_library(viz SOURCES topview.cc
  DEPS rigrecon::planar rigrecon::io rigrecon::linalg Eigen3::Eigen
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
rigrecon_add_test(viz_test SOURCES topview_test.cc DEPS rigrecon::viz)
