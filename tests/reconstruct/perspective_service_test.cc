// The service on a table rig (rigrecon-synth's `table` preset: 4 cameras 1.2-2.5 m from a tagged box, 70-100 deg
// lenses with barrel distortion and one fisheye; the rig YAML gives every camera's OpenCV calibration): the
// windows use the perspective model (docs/math.md §D.3) with the warm start from the rig estimate, the final
// estimate has every camera with its pose in metres, planar_motion_t carries model, units and T_camera_rig, and
// the cameras and trajectory agree with the renderer's truth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/observations.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_window.h"
#include "planar/planar_result_io.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/observation_events.h"
#include "rigrecon/tag_frame_t.hpp"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace rigrecon::reconstruct {
namespace {

namespace fs = std::filesystem;

using testing::TagFrameEvents;

// The renderer's truth resampled at the estimate's published frames (as tools/demo_truth.py does), in metres.
planar::PerspectivePlanarSolution TruthAtPublishedFrames(const synth::SynthOptions& so, const fs::path& dir,
                                                         const planar::PlanarResult& estimate) {
  const synth::Scene scene = synth::BuildScene(so);
  io::GroundTruth gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  gt.object_frames.clear();
  for (int64_t u : estimate.solution.utimes) {
    const synth::ObjectPose p = scene.PoseAt(u);
    gt.object_frames.push_back({u, p.angle, p.t, p.T_world_object().matrix()});
  }
  return planar::TruthToPerspectiveSolution(gt);
}

// Windows solved cold (not refined from the rig estimate: planar::PlanarPipeline's warm-start message).
int ColdWindows(const MemorySink& sink) {
  int cold = 0;
  for (const planar_motion_t& m : sink.planar) cold += m.message.find("refined from the rig estimate") == std::string::npos;
  return cold;
}

TEST(PerspectiveService, TableRigReplayGivesAPerspectiveEstimateOfEveryCamera) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 6;
  so.observation_noise_px = 0.2;
  const fs::path dir = fs::temp_directory_path() / ("perspective_service_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  synth::WriteRig(so, dir.string(), /*images=*/false);
  const config::RigConfig cfg = config::LoadRigConfig((dir / "rig.yaml").string());
  for (const auto& c : cfg.cameras) ASSERT_TRUE(c.model.has_value()) << c.id << ": the rig YAML gives intrinsics";
  const io::Observations obs = io::ReadObservations((dir / "observations.json").string());

  SolverSet solvers = MakeSolvers(cfg);
  MemorySink sink;
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  Reconstructor rec(cfg, opt, solvers.planar.get(), solvers.refplane.get(), &sink, [&now] { return now; });
  rec.Attach(&router);
  ReplayEvents(testing::TagFrameEvents(obs, cfg), &router, &rec, &now);
  const planar::PlanarResult estimate = rec.RigEstimate();
  const ReconstructorStats stats = rec.stats();
  std::vector<double> ms = stats.solve_ms;
  std::sort(ms.begin(), ms.end());
  std::printf("window solve wall ms: median %.1f, max %.1f (incl. the first, cold)\n", ms[ms.size() / 2], ms.back());
  std::printf("%ld windows, %ld OK, %ld merged; %s\n", static_cast<long>(stats.windows),
              static_cast<long>(stats.windows_ok), static_cast<long>(stats.windows_merged),
              estimate.BriefReport().c_str());
  ASSERT_TRUE(estimate.ok()) << estimate.message;
  EXPECT_EQ(estimate.model, planar::PlanarCameraModel::kPerspective);
  EXPECT_EQ(estimate.units, "m");
  ASSERT_EQ(estimate.solution.cameras.size(), 4u);
  for (const auto& c : estimate.solution.cameras) EXPECT_TRUE(c.perspective.has_value()) << c.id;
  EXPECT_GE(stats.windows_merged, stats.windows - 2);

  // The messages: every OK window is perspective with a pose for every camera.
  int ok_messages = 0, warm = 0;
  for (const planar_motion_t& m : sink.planar) {
    if (m.status != 0) continue;
    ++ok_messages;
    warm += m.message.find("refined from the rig estimate") != std::string::npos;
    EXPECT_EQ(m.model, "perspective");
    EXPECT_EQ(m.units, "m");
    ASSERT_EQ(m.T_camera_rig.size(), static_cast<std::size_t>(m.num_cameras));
    for (const auto& T : m.T_camera_rig) EXPECT_EQ(T[15], 1.0);
  }
  std::printf("%d OK windows, %d refined from the rig estimate alone\n", ok_messages, warm);
  EXPECT_GT(ok_messages, 0);
  EXPECT_GE(warm, ok_messages - 2);  // after the first window (and possibly a re-anchor) the warm start is enough

  // Against the truth, resampled at the published frames (as tools/demo_truth.py does), in metres.
  const planar::PerspectivePlanarSolution truth = TruthAtPublishedFrames(so, dir, estimate);
  planar::PerspectivePlanarSolution est;
  std::vector<camera::CameraModel> intrinsics;
  ASSERT_TRUE(planar::ToPerspectiveSolution(estimate.solution, &est, &intrinsics));
  const planar::PerspectiveErrors e = planar::EvaluatePerspectiveSolution(est, truth, /*fixed_scale=*/true);
  ASSERT_TRUE(e.valid) << e.message;
  const planar::PerspectiveErrors fitted = planar::EvaluatePerspectiveSolution(est, truth, /*fixed_scale=*/false);
  std::printf("fitted scale %.6f (tag size %.3f m); fitted: position max %.1f mm\n", fitted.scale, cfg.tags.object_tag_size,
              1000 * fitted.camera_position_max);
  std::printf("table rig, sigma 0.2 px: %d frames; cameras: orientation max %.3f deg, position max %.1f mm; "
              "trajectory RMS %.1f mm, angle max %.3f deg; points RMS %.1f mm; trajectory reprojection RMS %.3f px\n",
              e.num_frames, e.camera_orientation_max_deg, 1000 * e.camera_position_max, 1000 * e.t_rms,
              e.angle_max_rad * 180 / M_PI, 1000 * e.points_rms, estimate.rms_px);
  // The table-rig bounds (docs/math.md §D.3); measured: 0.04 deg, 1.7 mm, 0.4 mm, 0.255 px.
  EXPECT_GE(e.num_frames, 150);
  EXPECT_LT(e.camera_orientation_max_deg, 0.3);
  EXPECT_LT(e.camera_position_max, 0.010);
  EXPECT_LT(e.t_rms, 0.003);
  EXPECT_LT(estimate.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);  // 1.2 x the noise floor
  fs::remove_all(dir);
}

// One replay of a rendered table rig through the service (message time only), its final estimate scored against
// the truth at the published frames. The rig YAML is not told the clock offsets.
struct TableRun {
  planar::PlanarResult estimate;
  planar::PerspectiveErrors errors;
  int64_t first_utime = 0;  // µs, the earliest frame stamp
};
// The service's planar solver with the perspective solver's tag-pose start switched off (docs/math.md §D.3): the
// cold solve as it was before that start existed, for a test that needs a wrong first window.
class WithoutTagStart : public PlanarWindowSolver {
 public:
  explicit WithoutTagStart(PlanarWindowSolver* inner) : inner_(inner) {}
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override {
    planar::PlanarPipelineOptions o = options;
    o.perspective.try_tag_start = false;
    return inner_->Solve(obs, o);
  }

 private:
  PlanarWindowSolver* inner_;
};

TableRun ReplayTableRig(const synth::SynthOptions& so, const std::string& name, MemorySink* sink,
                        bool tag_start = true) {
  const fs::path dir = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  synth::WriteRig(so, dir.string(), /*images=*/false);
  config::RigConfig cfg = config::LoadRigConfig((dir / "rig.yaml").string());
  for (auto& c : cfg.cameras) c.clock_offset_us = 0;  // not told
  const io::Observations obs = io::ReadObservations((dir / "observations.json").string());
  SolverSet solvers = MakeSolvers(cfg);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  WithoutTagStart without(solvers.planar.get());
  Reconstructor rec(cfg, opt, tag_start ? solvers.planar.get() : &without, solvers.refplane.get(), sink,
                    [&now] { return now; });
  rec.Attach(&router);
  ReplayEvents(testing::TagFrameEvents(obs, cfg), &router, &rec, &now);
  TableRun run;
  run.estimate = rec.RigEstimate();
  run.first_utime = obs.frames.front().utime;
  for (const auto& f : obs.frames) run.first_utime = std::min(run.first_utime, f.utime);
  planar::PerspectivePlanarSolution est;
  std::vector<camera::CameraModel> intrinsics;
  if (run.estimate.ok() && planar::ToPerspectiveSolution(run.estimate.solution, &est, &intrinsics))
    run.errors = planar::EvaluatePerspectiveSolution(est, TruthAtPublishedFrames(so, dir, run.estimate), /*fixed_scale=*/true);
  fs::remove_all(dir);
  return run;
}

// A first window whose estimate is later replaced (re-anchored: seed 2 of the table rig, its first window at 3.8 px
// without the tag-pose start, which solves it now: switched off here to get that wrong window): the frames posed
// through the replaced estimate are posed again with the new one. Before, they kept ~100 px poses and the final
// estimate was NUMERICAL_FAILURE (trajectory RMS 30 px) although every window was OK at 0.2 px.
TEST(PerspectiveService, ReanchoredEstimatePosesTheTrajectoryAgain) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 8;
  so.observation_noise_px = 0.2;
  so.seed = 2;
  MemorySink sink;
  const TableRun run = ReplayTableRig(so, "perspective_service_reanchor_test", &sink, /*tag_start=*/false);
  int reanchored = 0;
  for (const planar_motion_t& m : sink.planar) reanchored += m.message.find("replaced the rig estimate") != std::string::npos;
  std::printf("%d re-anchored windows of %zu; %s\n", reanchored, sink.planar.size(), run.estimate.BriefReport().c_str());
  ASSERT_GE(reanchored, 1) << "the scene no longer re-anchors: the test needs another seed";
  ASSERT_TRUE(run.estimate.ok()) << run.estimate.message;
  EXPECT_LT(run.estimate.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);
  EXPECT_GE(run.estimate.solution.utimes.size(), static_cast<std::size_t>(0.9 * so.duration_s * 30));
}

// The same start-up with the tag-pose start (docs/math.md §D.3): the first (cold) window is at the noise floor,
// nothing is re-anchored, and the estimate is far closer to the truth than the re-anchored one above (measured:
// camera orientation 0.042 deg, position 9.3 mm, trajectory 0.5 mm, RMS 0.319 px; the re-anchored one: 0.25 deg,
// 2.5 m, 240 mm with a reprojection RMS of 0.26 px -- a per-camera gauge gone wrong that the RMS does not show).
// The trajectory's frames are posed again with the final cameras at the end (Trajectory::Repose); before, they
// kept the poses of the first windows' cameras: trajectory 4.4 mm, RMS 0.568 px with every window at 0.23 px.
TEST(PerspectiveService, TagPoseStartSolvesTheFirstWindowOfTheStartUp) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 8;
  so.observation_noise_px = 0.2;
  so.seed = 2;
  MemorySink sink;
  const TableRun run = ReplayTableRig(so, "perspective_service_tag_start_test", &sink);
  ASSERT_FALSE(sink.planar.empty());
  const planar_motion_t& first = sink.planar.front();
  std::printf("first window: %s %.3f px %s; %s\n", first.status == 0 ? "OK" : "not OK", first.rms_px,
              first.message.c_str(), run.estimate.BriefReport().c_str());
  std::printf("cameras: orientation max %.3f deg, position max %.1f mm; trajectory RMS %.1f mm\n",
              run.errors.camera_orientation_max_deg, 1000 * run.errors.camera_position_max, 1000 * run.errors.t_rms);
  EXPECT_EQ(first.status, 0);
  EXPECT_LT(first.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);
  for (const planar_motion_t& m : sink.planar)
    EXPECT_EQ(m.message.find("replaced the rig estimate"), std::string::npos) << m.message;
  ASSERT_TRUE(run.estimate.ok()) << run.estimate.message;
  ASSERT_TRUE(run.errors.valid) << run.errors.message;
  EXPECT_LT(run.errors.camera_orientation_max_deg, 0.3);
  EXPECT_LT(run.errors.camera_position_max, 0.05);  // m
  EXPECT_LT(run.errors.t_rms, 0.002);               // m
  EXPECT_LT(run.estimate.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);
}

// The same rig rendered with camera clock offsets of tens of ms that the service is not told: the live estimate is
// refined in the perspective model (clock_perspective.h, docs/math.md §D.5) and applied; the offsets end within
// 1 ms of the truth and the estimate meets the table-rig bounds.
TEST(PerspectiveService, TableRigWithUntoldClockOffsets) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 10;
  so.observation_noise_px = 0.2;
  so.clock_offsets_us = {0, 23'000, -31'000, 38'000};
  MemorySink sink, again;
  const TableRun run = ReplayTableRig(so, "perspective_service_clock_test", &sink);
  const planar::PlanarResult& estimate = run.estimate;
  ASSERT_FALSE(sink.status.empty());
  // The offsets applied are the same in a second replay (message time only). (The perspective window solves
  // themselves differ between replays in the last bits of their RMS, before any clock estimate: not byte-identical.)
#if !defined(__SANITIZE_ADDRESS__)  // the second replay only in the Release tree (minutes under ASan)
  ReplayTableRig(so, "perspective_service_clock_test_again", &again);
  ASSERT_EQ(again.status.size(), sink.status.size());
  for (std::size_t i = 0; i < sink.status.size(); ++i) {
    EXPECT_EQ(again.status[i].clock_offset_us, sink.status[i].clock_offset_us) << i;
  }
#endif
  const reconstruct_status_t& st = sink.status.back();
  double worst = 0.0;
  for (std::size_t k = 1; k < 4; ++k) {
    const double err = (st.clock_offset_us[k] - st.clock_offset_us[0]) - static_cast<double>(so.clock_offsets_us[k]);
    std::printf("camera %zu: offset %.1f us (truth %ld), std %.1f us\n", k, st.clock_offset_us[k] - st.clock_offset_us[0],
                static_cast<long>(so.clock_offsets_us[k]), st.clock_offset_std_us[k]);
    worst = std::max(worst, std::abs(err));
  }
  std::printf("clock: %s; %s\n", st.clock_state.c_str(), st.clock_message.c_str());
  std::printf("%s\n", estimate.BriefReport().c_str());
  EXPECT_LE(worst, 1000.0);
  ASSERT_TRUE(estimate.ok()) << estimate.message;
  const planar::PerspectiveErrors& e = run.errors;
  ASSERT_TRUE(e.valid) << e.message;
  std::printf("untold offsets: %d frames; cameras: orientation max %.3f deg, position max %.1f mm; trajectory RMS "
              "%.1f mm; reprojection RMS %.3f px\n", e.num_frames, e.camera_orientation_max_deg,
              1000 * e.camera_position_max, 1000 * e.t_rms, estimate.rms_px);
  EXPECT_LT(e.camera_orientation_max_deg, 0.3);
  EXPECT_LT(e.camera_position_max, 0.010);
  EXPECT_LT(e.t_rms, 0.003);
  EXPECT_LT(estimate.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);
  // Two cold (multi-start) windows: the first, and the first after the clock restart. The windows in between run
  // on clocks tens of ms apart, above the 2 px warm gate, and stay warm while the offsets are unverified (live,
  // a cold window costs 0.25-0.35 s: bench/RESULTS.md, session 23).
  EXPECT_EQ(ColdWindows(sink), 2);
}

// Offsets beyond the synchroniser's tolerance (reconstruct.sync_tolerance_us, 40 ms): before the first estimate
// those cameras never synchronise and the rig estimate lacks them, so the first estimate comes from the raw tracks
// alone (clock_perspective.h "live start"). Within 10 s of the start every offset is within 1 ms of the truth, and the
// final estimate is within 10 % of the same rig's with synchronised clocks (same seed: the same exposures and noise,
// only the stamps differ).
TEST(PerspectiveService, TableRigWithOffsetsBeyondTheSyncTolerance) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "Release tree only (minutes under ASan); TableRigWithUntoldClockOffsets takes the same path there";
#endif
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 12;
  so.observation_noise_px = 0.2;
  synth::SynthOptions synced = so;
  synced.clock_offsets_us = {0, 0, 0, 0};
  so.clock_offsets_us = {0, -55'000, 48'000, -42'500};
  MemorySink sink, synced_sink;
  const TableRun run = ReplayTableRig(so, "perspective_service_far_test", &sink);
  const TableRun ref = ReplayTableRig(synced, "perspective_service_synced_test", &synced_sink);
  ASSERT_FALSE(sink.status.empty());
  auto worst_error = [&](const reconstruct_status_t& st) {
    double worst = 0.0;
    for (std::size_t k = 1; k < 4; ++k)
      worst = std::max(worst, std::abs((st.clock_offset_us[k] - st.clock_offset_us[0]) -
                                       static_cast<double>(so.clock_offsets_us[k])));
    return worst;
  };
  // The first status (one per second of message time) from which on every offset stays within 1 ms.
  int64_t within_since = -1;
  for (const reconstruct_status_t& st : sink.status) {
    if (worst_error(st) <= 1000.0) {
      if (within_since < 0) within_since = st.utime;
    } else {
      within_since = -1;
    }
  }
  const reconstruct_status_t& st = sink.status.back();
  for (std::size_t k = 1; k < 4; ++k)
    std::printf("camera %zu: offset %.1f us (truth %ld), std %.1f us\n", k, st.clock_offset_us[k] - st.clock_offset_us[0],
                static_cast<long>(so.clock_offsets_us[k]), st.clock_offset_std_us[k]);
  std::printf("clock: %s; %s; within 1 ms from %.1f s on\n", st.clock_state.c_str(), st.clock_message.c_str(),
              within_since < 0 ? -1.0 : 1e-6 * static_cast<double>(within_since - run.first_utime));
  ASSERT_GE(within_since, 0) << "the offsets never stayed within 1 ms";
  EXPECT_LE(within_since - run.first_utime, 10'000'000);
  ASSERT_TRUE(run.estimate.ok()) << run.estimate.message;
  ASSERT_TRUE(ref.estimate.ok()) << ref.estimate.message;
  ASSERT_EQ(run.estimate.solution.cameras.size(), 4u);
  const planar::PerspectiveErrors& e = run.errors;
  const planar::PerspectiveErrors& r = ref.errors;
  ASSERT_TRUE(e.valid) << e.message;
  ASSERT_TRUE(r.valid) << r.message;
  std::printf("untold offsets beyond the tolerance / synchronised clocks: %d / %d frames; camera orientation max "
              "%.4f / %.4f deg, position max %.3f / %.3f mm; trajectory RMS %.4f / %.4f mm; reprojection RMS %.4f / "
              "%.4f px\n", e.num_frames, r.num_frames, e.camera_orientation_max_deg, r.camera_orientation_max_deg,
              1000 * e.camera_position_max, 1000 * r.camera_position_max, 1000 * e.t_rms, 1000 * r.t_rms,
              run.estimate.rms_px, ref.estimate.rms_px);
  EXPECT_LT(e.camera_orientation_max_deg, 0.3);
  EXPECT_LT(e.camera_position_max, 0.010);
  EXPECT_LT(e.t_rms, 0.003);
  EXPECT_LT(run.estimate.rms_px, 1.2 * std::sqrt(2.0) * so.observation_noise_px);
  // Within 10 % of the synchronised rig's accuracy (issue: "the final reconstruction is within 10 % of the accuracy
  // of the same rig rendered synchronised").
  EXPECT_LE(e.camera_orientation_max_deg, 1.1 * r.camera_orientation_max_deg);
  EXPECT_LE(e.camera_position_max, 1.1 * r.camera_position_max);
  EXPECT_LE(e.t_rms, 1.1 * r.t_rms);
  EXPECT_LE(run.estimate.rms_px, 1.1 * ref.estimate.rms_px);
}

}  // namespace
}  // namespace rigrecon::reconstruct
