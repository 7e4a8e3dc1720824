# Camera clock offsets from the tracks alone (docs/math.md §D.2): the estimator, observations <-> tracks and
# resampling onto the reference timeline, and a scene generator with per-camera exposure times.
rigrecon_add_library(timesync
  SOURCES time_offsets.cc synchronise.cc
  DEPS rigrecon::common rigrecon::io Eigen3::Eigen
  PRIVATE_DEPS rigrecon::linalg)
# The offsets refined in the perspective model (docs/math.md §D.5): needs the perspective planar solver.
rigrecon_add_library(timesync_perspective
  SOURCES perspective_offsets.cc
  DEPS rigrecon::timesync rigrecon::planar rigrecon::camera Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
rigrecon_add_library(timesync_scene
  SOURCES timesync_scene.cc
  DEPS rigrecon::timesync rigrecon::planar)

rigrecon_add_test(time_offsets_test SOURCES time_offsets_test.cc DEPS rigrecon::timesync_scene rigrecon::planar)
rigrecon_add_test(time_offsets_noise_test SOURCES time_offsets_noise_test.cc DEPS rigrecon::timesync_scene
  LABELS slow)
rigrecon_add_test(timesync_cli_test SOURCES timesync_cli_test.cc DEPS rigrecon::timesync_scene rigrecon::planar_cli)
if(TARGET rigrecon::synth)
  rigrecon_add_test(synth_timing_test SOURCES synth_timing_test.cc DEPS rigrecon::synth rigrecon::timesync)
endif()
# nosan for time: 104 s under ASan (6 s in Release), where it passes since the one-Eigen-allocator fix
# (cmake/RigreconHelpers.cmake); the same code runs under ASan in timesync_cli_test and
# reconstruct_perspective_service_test.
rigrecon_add_test(perspective_offsets_test SOURCES perspective_offsets_test.cc
  DEPS rigrecon::timesync_perspective rigrecon::timesync_scene LABELS nosan)
# nosan: 20 seeds x 10 s take ~2 min in Release; the same code runs under ASan in perspective_offsets_test and
# timesync_cli_test.
rigrecon_add_test(perspective_offsets_noise_test SOURCES perspective_offsets_noise_test.cc
  DEPS rigrecon::timesync_perspective rigrecon::timesync_scene LABELS slow nosan)
