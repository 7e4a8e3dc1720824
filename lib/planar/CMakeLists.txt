# Planar-motion solver (Angst & Pollefeys, ECCV 2010; MATH.md A), its scene generator, scoring and refinement.
rigrecon_add_library(planar
  SOURCES planar_solver.cc planar_scene.cc planar_eval.cc planar_refine.cc
  DEPS rigrecon::common rigrecon::io Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)

rigrecon_add_test(planar_solver_test SOURCES planar_solver_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_degenerate_test SOURCES planar_degenerate_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_refine_test SOURCES planar_refine_test.cc DEPS rigrecon::planar)
