rigrecon_add_library(refplane
  SOURCES refplane_solver.cc null_space.cc geometry.cc scene.cc alignment.cc
  DEPS rigrecon::common Eigen3::Eigen
  PRIVATE_DEPS SuiteSparse::CHOLMOD)
rigrecon_add_test(refplane_test SOURCES refplane_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_diagnostics_test SOURCES refplane_diagnostics_test.cc DEPS rigrecon::refplane)
