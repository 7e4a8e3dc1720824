# Planar-motion solver (Angst & Pollefeys, ECCV 2010; docs/math.md §A), its scene generator, scoring and refinement.
rigrecon_add_library(planar
  SOURCES planar_solver.cc planar_solver_steps.cc planar_pipeline.cc planar_scene.cc planar_alignment.cc planar_refinement.cc
          planar_result_io.cc planar_names.cc
          perspective_solver.cc perspective_projection.cc perspective_scene.cc perspective_eval.cc perspective_window.cc perspective_tag_start.cc
  DEPS rigrecon::common rigrecon::io rigrecon::camera Eigen3::Eigen
  PRIVATE_DEPS rigrecon::linalg Ceres::ceres)

rigrecon_add_test(planar_solver_test SOURCES planar_solver_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_solver_steps_test SOURCES planar_solver_steps_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_pipeline_test SOURCES planar_pipeline_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_degenerate_test SOURCES planar_degenerate_test.cc DEPS rigrecon::planar)
# nosan: the accuracy sweep (many scenes, multi-start + Ceres) takes 145 s under ASan, the longest test of that
# tree; the same code runs under ASan in perspective_pipeline_test and the perspective service test.
rigrecon_add_test(perspective_projection_test SOURCES perspective_projection_test.cc DEPS rigrecon::planar Ceres::ceres)
rigrecon_add_test(perspective_solver_test SOURCES perspective_solver_test.cc DEPS rigrecon::planar LABELS slow nosan)
rigrecon_add_test(perspective_tag_start_test SOURCES perspective_tag_start_test.cc DEPS rigrecon::planar)
rigrecon_add_test(perspective_pipeline_test SOURCES perspective_pipeline_test.cc DEPS rigrecon::planar)
rigrecon_add_test(planar_refinement_test SOURCES planar_refinement_test.cc DEPS rigrecon::planar Ceres::ceres)

# Result JSON and the batch-tool subcommands.
rigrecon_add_library(planar_cli
  SOURCES planar_cli.cc
  DEPS rigrecon::planar rigrecon::io rigrecon::timesync rigrecon::timesync_perspective rigrecon::interop CLI11::CLI11)
rigrecon_add_test(planar_cli_test SOURCES planar_cli_test.cc DEPS rigrecon::planar_cli)
if(RIGRECON_BUILD_TOOLS)
  # End to end through the binaries: generator -> rigrecon-solve planar -> rigrecon-eval planar.
  rigrecon_add_script_test(planar_batch_tools
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/planar_batch_test.sh ${PROJECT_BINARY_DIR}/bin
    LABELS e2e)
endif()
rigrecon_add_test(planar_alignment_test SOURCES planar_alignment_test.cc DEPS rigrecon::planar)
