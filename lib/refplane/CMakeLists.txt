# rigrecon::refplane: the Rother-Carlsson solver, its diagnostics, scene generator, alignment, result I/O,
# bundle adjustment and the Sturm-Triggs baseline. SuiteSparse stays private (no public header includes it).
rigrecon_add_library(refplane
  SOURCES refplane_solver.cc refplane_null_space.cc refplane_geometry.cc refplane_scene.cc refplane_alignment.cc
          refplane_result_io.cc refplane_names.cc refplane_refinement.cc refplane_calibration.cc refplane_reference.cc
          refplane_vanishing_io.cc refplane_weighting.cc refplane_metric_frame.cc
  DEPS rigrecon::common rigrecon::camera rigrecon::io Eigen3::Eigen
  PRIVATE_DEPS rigrecon::linalg SuiteSparse::CHOLMOD Ceres::ceres)
# rigrecon::refplane_cli: the rigrecon-solve / rigrecon-eval subcommands (picked up by tools/solve, tools/eval).
rigrecon_add_library(refplane_cli
  SOURCES refplane_cli.cc
  DEPS rigrecon::refplane rigrecon::interop CLI11::CLI11)
rigrecon_add_test(refplane_test SOURCES refplane_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_diagnostics_test SOURCES refplane_diagnostics_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_calibration_test SOURCES refplane_calibration_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_tools_test SOURCES refplane_tools_test.cc DEPS rigrecon::refplane_cli rigrecon::refplane)
rigrecon_add_test(refplane_status_test SOURCES refplane_status_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_reference_test SOURCES refplane_reference_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_solver_steps_test SOURCES refplane_solver_steps_test.cc DEPS rigrecon::refplane)
rigrecon_add_test(refplane_weighting_test SOURCES refplane_weighting_test.cc DEPS rigrecon::refplane LABELS slow)
rigrecon_add_test(refplane_metric_frame_test SOURCES refplane_metric_frame_test.cc DEPS rigrecon::refplane)
