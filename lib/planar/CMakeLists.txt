# Planar-motion solver (Angst & Pollefeys, ECCV 2010; MATH.md A), its scene generator, scoring and refinement.
rigrecon_add_library(planar
  SOURCES planar_solver.cc planar_scene.cc planar_eval.cc
  DEPS rigrecon::common rigrecon::io Eigen3::Eigen)

rigrecon_add_test(planar_solver_test SOURCES planar_solver_test.cc DEPS rigrecon::planar)
