#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/check.h"
#include "config/rig_config.h"

namespace rigrecon::config {
namespace {

constexpr const char* kRig = R"(
rig: test
lcm: {url: "memq://", channel_prefix: "A.", channel_suffix: ""}
tags: {family: tag36h11, object_ids: [0, 1, 2], world_ids: [10], reference_id: 20}
detector: {quad_decimate: 1.5, nthreads: 2, max_hamming: 1}
cameras:
  - {id: cam0, backend: images, source: cam0, timestamps: cam0/timestamps.txt, clock_offset_us: -33333}
  - {id: cam1, backend: v4l2, source: /dev/video3, width: 1280, height: 720, pixel_format: MJPG}
reconstruct: {window: 40, step: 5}
)";

TEST(RigConfig, ParsesAndResolvesPaths) {
  const RigConfig c = ParseRigConfig(kRig, "/data/rig");
  EXPECT_EQ(c.name, "test");
  EXPECT_EQ(c.lcm.url, "memq://");
  EXPECT_EQ(c.lcm.channel_prefix, "A.");
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.cameras[0].source, "/data/rig/cam0");
  EXPECT_EQ(c.cameras[0].timestamps, "/data/rig/cam0/timestamps.txt");
  EXPECT_EQ(c.cameras[0].clock_offset_us, -33333);
  EXPECT_EQ(c.cameras[1].source, "/dev/video3");
  EXPECT_EQ(c.cameras[1].pixel_format, "MJPG");
  EXPECT_EQ(c.detector.quad_decimate, 1.5);
  EXPECT_EQ(c.detector.nthreads, 2);
  EXPECT_EQ(c.detector.family, "tag36h11");
  EXPECT_EQ(*c.tags.reference_id, 20);
  EXPECT_EQ(c.reconstruct.window, 40);
  EXPECT_EQ(c.reconstruct.keyframe_history, 600);
  EXPECT_NE(c.FindCamera("cam1"), nullptr);
  EXPECT_EQ(c.FindCamera("cam7"), nullptr);
}

TEST(RigConfig, YamlRoundTrip) {
  const RigConfig c = ParseRigConfig(kRig, "/data/rig");
  const RigConfig back = ParseRigConfig(RigConfigToYaml(c), "/elsewhere");
  EXPECT_EQ(back.cameras[0].source, "/data/rig/cam0");
  EXPECT_EQ(back.cameras[1].width, 1280);
  EXPECT_EQ(back.tags.object_ids, c.tags.object_ids);
  EXPECT_EQ(back.reconstruct.step, 5);
}

void ExpectError(const std::string& yaml, const std::string& fragment) {
  try {
    ParseRigConfig(yaml, "/x");
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(RigConfig, BadInputNamesTheProblem) {
  ExpectError("cameras: [{id: a, backend: webcam, source: x}]", "backend must be");
  ExpectError("cameras: [{id: a, source: x}, {id: a, source: y}]", "appears twice");
  ExpectError("cameras: [{id: 'a b', source: x}]", "id may only contain");
  ExpectError("cameras: [{id: a}]", "source is required");
  ExpectError("reconstruct: {window: 5}", "window must be >= 14");
  ExpectError("detector: {quad_decimate: fast}", "quad_decimate");
  ExpectError("detector: {family: aruco}", "unknown tag family");
  ExpectError("tags: {object_ids: [1, 2], world_ids: [2]}", "listed twice");
  ExpectError("camras: []", "unknown key 'camras'");
  ExpectError("{{{", "invalid YAML");
  EXPECT_THROW(LoadRigConfig("/nonexistent/rig.yaml"), InputError);
}

// Every reconstruct: key set to a non-default value reaches the effective options, and --print-config's YAML
// (RigConfigToYaml) gives the same options back.
constexpr const char* kEveryReconstructKey = R"(
cameras: [{id: cam0, source: cam0}]
tags: {object_ids: [1]}
reconstruct:
  window: 30
  step: 3
  period_us: 20000
  sync_tolerance_us: 25000
  keyframe_history: 300
  refine: false
  max_buffer_frames: 64
  keyframe_min_coverage: 0.6
  sync_max_delay_us: 90000
  backwards_tolerance_us: 150000
  merge_max_rms_px: 4.5
  merge_max_camera_rel: 0.2
  merge_min_windows_for_gate: 5
  reanchor_rms_ratio: 0.3
  reanchor_min_rig_rms_px: 0.4
  refplane_period_us: 3000000
  refplane_max_object_frames: 3
  status_period_us: 500000
  max_trajectory_frames: 10000
  warm_start: false
  live_async_solve: false
  live_refine_budget_ms: 40
  live_solver_threads: 1
  live_background_nice: 4
  solver:
    planar_max_iterations: 7
    planar_function_tolerance: 1.0e-5
    planar_parameter_tolerance: 1.0e-7
    refplane_check_visibility: true
    refplane_near_plane: iterative
    refplane_near_plane_threshold: 0.1
    refplane_reweight_max_iterations: 4
)";

void ExpectEveryReconstructKey(const ReconstructConfig& r) {
  EXPECT_EQ(r.window, 30);
  EXPECT_EQ(r.step, 3);
  EXPECT_EQ(r.period_us, 20000);
  EXPECT_EQ(r.sync_tolerance_us, 25000);
  EXPECT_EQ(r.keyframe_history, 300);
  EXPECT_FALSE(r.refine);
  EXPECT_EQ(r.max_buffer_frames, 64);
  EXPECT_EQ(r.keyframe_min_coverage, 0.6);
  EXPECT_EQ(r.sync_max_delay_us, 90000);
  EXPECT_EQ(r.backwards_tolerance_us, 150000);
  EXPECT_EQ(r.merge_max_rms_px, 4.5);
  EXPECT_EQ(r.merge_max_camera_rel, 0.2);
  EXPECT_EQ(r.merge_min_windows_for_gate, 5);
  EXPECT_EQ(r.reanchor_rms_ratio, 0.3);
  EXPECT_EQ(r.reanchor_min_rig_rms_px, 0.4);
  EXPECT_EQ(r.refplane_period_us, 3000000);
  EXPECT_EQ(r.refplane_max_object_frames, 3);
  EXPECT_EQ(r.status_period_us, 500000);
  EXPECT_EQ(r.max_trajectory_frames, 10000);
  EXPECT_FALSE(r.warm_start);
  EXPECT_FALSE(r.live_async_solve);
  EXPECT_EQ(r.live_refine_budget_ms, 40);
  EXPECT_EQ(r.live_solver_threads, 1);
  EXPECT_EQ(r.live_background_nice, 4);
  EXPECT_EQ(r.solver.planar_max_iterations, 7);
  EXPECT_EQ(r.solver.planar_function_tolerance, 1e-5);
  EXPECT_EQ(r.solver.planar_parameter_tolerance, 1e-7);
  EXPECT_TRUE(r.solver.refplane_check_visibility);
  EXPECT_EQ(r.solver.refplane_near_plane, "iterative");
  EXPECT_EQ(r.solver.refplane_near_plane_threshold, 0.1);
  EXPECT_EQ(r.solver.refplane_reweight_max_iterations, 4);
}

TEST(RigConfig, EveryReconstructKeyReachesTheEffectiveOptions) {
  const RigConfig c = ParseRigConfig(kEveryReconstructKey, "/x");
  ExpectEveryReconstructKey(c.reconstruct);
  ExpectEveryReconstructKey(ParseRigConfig(RigConfigToYaml(c), "/x").reconstruct);
}

TEST(RigConfig, ReconstructDefaultsArePrinted) {
  const RigConfig c = ParseRigConfig("cameras: [{id: cam0, source: cam0}]", "/x");
  const ReconstructConfig d;
  EXPECT_EQ(c.reconstruct.merge_max_rms_px, d.merge_max_rms_px);
  const std::string yaml = RigConfigToYaml(c);
  for (const char* key : {"merge_max_camera_rel: 0.3", "live_refine_budget_ms: 25", "live_solver_threads: 2",
                          "live_background_nice: 10",
                          "refplane_near_plane: threshold",
                          "planar_max_iterations: 10", "sync_max_delay_us: -1", "family: tag36h11"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " not in\n" << yaml;
  }
}

TEST(RigConfig, ReconstructValuesAreBounded) {
  ExpectError("reconstruct: {step: 200000}", "reconstruct.step must be in [1, 100000]");
  ExpectError("reconstruct: {keyframe_min_coverage: 1.5}", "keyframe_min_coverage");
  ExpectError("reconstruct: {sync_max_delay_us: -5}", "sync_max_delay_us");
  ExpectError("reconstruct: {merge_max_rms_px: 0}", "merge_max_rms_px must be positive");
  ExpectError("reconstruct: {merge_max_camera_rel: .nan}", "merge_max_camera_rel");
  ExpectError("reconstruct: {reanchor_rms_ratio: 1}", "reanchor_rms_ratio must be in [0, 1)");
  ExpectError("reconstruct: {refplane_max_object_frames: 61}", "refplane_max_object_frames");
  ExpectError("reconstruct: {status_period_us: 0}", "status_period_us");
  ExpectError("reconstruct: {live_refine_budget_ms: -1}", "live_refine_budget_ms");
  ExpectError("reconstruct: {live_solver_threads: 0}", "live_solver_threads");
  ExpectError("reconstruct: {live_background_nice: 20}", "live_background_nice");
  ExpectError("reconstruct: {live_background_nice: -1}", "live_background_nice");
  ExpectError("reconstruct: {window: 6000, keyframe_history: 6000}", "window must be <= 5000");
  ExpectError("reconstruct: {solver: {refplane_near_plane: sometimes}}", "refplane_near_plane must be");
  ExpectError("reconstruct: {solver: {planar_max_iterations: 0}}", "planar_max_iterations");
  ExpectError("reconstruct: {solver: {planar_tolerance: 1}}", "unknown key 'planar_tolerance'");
  ExpectError("reconstruct: {merge_gate: 1}", "unknown key 'merge_gate'");
  ExpectError("reconstruct: {clock: {period_us: 10}}", "reconstruct.clock.period_us");
  ExpectError("reconstruct: {clock: {verified_period_us: 4000000000}}", "reconstruct.clock.verified_period_us");
  ExpectError("reconstruct: {clock: {min_history_us: 9000000}}", "reconstruct.clock.min_history_us");
  ExpectError("reconstruct: {clock: {apply_max_std_us: 0}}", "apply_max_std_us must be positive");
  ExpectError("reconstruct: {clock: {jump_threshold_us: .nan}}", "jump_threshold_us");
  ExpectError("reconstruct: {clock: {estimated: true}}", "unknown key 'estimated'");
}

TEST(RigConfig, ClockEstimationKeysParseAndPrint) {
  const RigConfig c = ParseRigConfig(
      "cameras: [{id: cam0, source: cam0}]\nreconstruct: {clock: {estimate: false, period_us: 5000000, max_points: 20,"
      " apply_max_std_us: 300, verified_period_us: 30000000}}", "/x");
  EXPECT_FALSE(c.reconstruct.clock.estimate);
  EXPECT_EQ(c.reconstruct.clock.period_us, 5'000'000);
  EXPECT_EQ(c.reconstruct.clock.verified_period_us, 30'000'000);
  EXPECT_EQ(c.reconstruct.clock.max_points, 20);
  EXPECT_EQ(c.reconstruct.clock.apply_max_std_us, 300);
  EXPECT_EQ(c.reconstruct.clock.history_us, ClockEstimationConfig{}.history_us);
  const std::string yaml = RigConfigToYaml(c);
  for (const char* key : {"clock:", "estimate: false", "period_us: 5000000", "jump_threshold_us: 10000"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " not in\n" << yaml;
  }
  const RigConfig again = ParseRigConfig(yaml, "/x");
  EXPECT_EQ(again.reconstruct.clock.max_points, 20);
  EXPECT_FALSE(again.reconstruct.clock.estimate);
}

TEST(RigConfig, DetectorChecksAreTheDetectorsOwn) {
  ExpectError("detector: {nthreads: 0}", "detector.nthreads must be in 1..64");
  ExpectError("detector: {max_hamming: 4}", "detector.max_hamming must be in 0..3");
  ExpectError("detector: {min_decision_margin: -1}", "detector.min_decision_margin");
  ExpectError("detector: {quad_sigma: .inf}", "detector.quad_sigma must be finite");
  // A negative quad_sigma sharpens (libapriltag), so it is accepted.
  EXPECT_EQ(ParseRigConfig("detector: {quad_sigma: -0.8}", "/x").detector.quad_sigma, -0.8);
}

// Issue 14 items 1, 6, 7, 13: values that were accepted and then crashed or hung a process (quad_decimate
// 1e308, quad_sigma 1000, period_us 1, clock_offset_us 9e18, reference_id -4) and an intrinsics file that is
// missing, a directory or unreadable. Each is refused at start-up, naming the key.
TEST(HostileConfig, ValuesOutsideWhatMakesSenseAreRefused) {
  ExpectError("detector: {quad_decimate: 1e308}", "quad_decimate must be in 1..32");
  ExpectError("detector: {quad_decimate: 1000}", "quad_decimate must be in 1..32");
  ExpectError("detector: {quad_sigma: 1000}", "quad_sigma must be in -10..10");
  ExpectError("reconstruct: {period_us: 1}", "period_us must be in 1000..10000000");
  ExpectError("reconstruct: {period_us: 100000000000}", "period_us must be in");
  ExpectError("reconstruct: {sync_tolerance_us: 9000000000000000000}", "sync_tolerance_us must be <=");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: 9000000000000000000}]", "clock_offset_us must be within");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: 1000000000000000}]", "clock_offset_us must be within");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: -1000000000000000}]", "clock_offset_us must be within");
  ExpectError("tags: {reference_id: -4}", "reference_id: negative");
  ExpectError("cameras: [{id: a, backend: v4l2, source: /dev/video0, width: 100000}]", "<= 16384");
  // Sane values still load.
  EXPECT_NO_THROW(ParseRigConfig("cameras: [{id: a, source: x, clock_offset_us: -3600000000}]\n"
                                 "reconstruct: {period_us: 1000}\ndetector: {quad_decimate: 32, quad_sigma: 10}", "/x"));
}

TEST(HostileConfig, IntrinsicsFileMustBeAReadableRegularFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "rigrecon_hostile_config";
  std::filesystem::create_directories(dir);
  const std::string yaml_prefix = "cameras: [{id: a, source: x, intrinsics: ";
  ExpectError(yaml_prefix + "missing.yaml}]", "intrinsics file '/x/missing.yaml' does not exist");
  try {
    ParseRigConfig(yaml_prefix + dir.string() + "}]", "/x");
    ADD_FAILURE() << "a directory was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is not a regular file"), std::string::npos) << e.what();
  }
  const std::string empty = (dir / "empty.yaml").string();
  std::ofstream(empty).close();
  EXPECT_THROW(ParseRigConfig(yaml_prefix + empty + "}]", "/x"), InputError);
  const std::string good = (dir / "cam.yaml").string();
  std::ofstream(good) << "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
                          "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]\n"
                          "distortion_coefficients: !!opencv-matrix\n  rows: 1\n  cols: 5\n  dt: d\n  data: [0, 0, 0, 0, 0]\n";
  EXPECT_NO_THROW(ParseRigConfig(yaml_prefix + good + "}]", "/x"));
  if (::geteuid() != 0) {  // root reads anything
    std::filesystem::permissions(good, std::filesystem::perms::none);
    EXPECT_THROW(ParseRigConfig(yaml_prefix + good + "}]", "/x"), InputError);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rigrecon::config
