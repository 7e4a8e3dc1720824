// The reconstruction service estimating the cameras' clock offsets live (clock_estimator.h, docs/math.md §D.4),
// driven in-process on the synthetic rig with offsets the service is not told: the estimate within 1 ms of the
// truth within 10 s, the reconstruction then as good as with the offsets configured, deterministic replay, a
// camera's clock step, and degenerate motion reported but not applied.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/oracle_run.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::OracleSolver;
using testing::SceneOptions;
using testing::SyntheticRig;

using Run = testing::OracleRun;

std::unique_ptr<Run> RunPipeline(const SyntheticRig& rig, const config::RigConfig& cfg) {
  return testing::RunWithOracle(rig, cfg, testing::ToEvents(rig.Events()));
}

// Largest |offset error| (µs) over the cameras, relative to camera 0 as the truth is (the service keeps the
// reference camera's configured offset).
double MaxRelativeError(const reconstruct_status_t& s, const std::vector<int64_t>& truth) {
  double worst = 0;
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const double est = s.clock_offset_us[k] - s.clock_offset_us[0];
    worst = std::max(worst, std::abs(est - static_cast<double>(truth[k] - truth[0])));
  }
  return worst;
}

// Seconds from the start until the published offsets are within `tol_us` of the truth and stay there; -1 never.
double SettledAfter(const Run& run, const SceneOptions& so, const std::vector<int64_t>& truth, double tol_us) {
  double settled = -1;
  for (const auto& s : run.sink.status) {
    if (MaxRelativeError(s, truth) <= tol_us) {
      if (settled < 0) settled = static_cast<double>(s.utime - so.start_utime) * 1e-6;
    } else {
      settled = -1;
    }
  }
  return settled;
}

TEST(ClockService, UnconfiguredOffsetsEstimatedWithinTenSecondsAndReconstructionAsSynchronised) {
  SceneOptions so;
  so.duration_s = 16;
  so.noise_px = 0.3;
  so.seed = 3;
  so.clock_offset_us = {12'000, 45'333, -21'000, 58'000};  // up to 2 frame periods apart, never told
  const SyntheticRig rig(so);
  config::RigConfig told_cfg = rig.Config(30, 10, /*configure_offsets=*/true);
  told_cfg.reconstruct.clock.estimate = true;  // the same service, told: estimates confirm, never move them far
  const auto told = RunPipeline(rig, told_cfg);
  const auto found = RunPipeline(rig, rig.Config(30, 10, /*configure_offsets=*/false));
  ASSERT_FALSE(found->sink.status.empty());
  const reconstruct_status_t& last = found->sink.status.back();
  const double settled = SettledAfter(*found, so, so.clock_offset_us, 1000.0);
  std::printf("offsets within 1 ms after %.1f s (final error %.0f us; %lld estimates, %lld applied); rms %.4f px told, "
              "%.4f px estimated\n",
              settled, MaxRelativeError(last, so.clock_offset_us), static_cast<long long>(last.clock_estimates),
              static_cast<long long>(last.clock_applied), told->estimate.rms_px, found->estimate.rms_px);
  EXPECT_GE(settled, 0.0);
  EXPECT_LE(settled, 10.0);
  EXPECT_GE(last.clock_applied, 1);
  // Later estimates need not all be OK (an 8 s stretch where every camera sees only the coplanar top tags
  // spans 4 of the 5 dimensions: reported, not applied), but none moved the offsets away from the truth.
  EXPECT_LE(MaxRelativeError(last, so.clock_offset_us), 1000.0);
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_GT(last.clock_offset_std_us[k], 0.0);
    EXPECT_LT(last.clock_offset_std_us[k], 500.0);
    EXPECT_EQ(last.clock_camera_state[k], "estimated");
  }
  EXPECT_EQ(last.clock_camera_state[0], "reference");
  // The reconstruction after the estimate is within 10 % of the one with the offsets configured.
  EXPECT_LE(found->estimate.rms_px, 1.1 * told->estimate.rms_px);
  EXPECT_GT(found->stats.windows_merged, 10);
}

TEST(ClockService, ReplayWithEstimationIsByteIdentical) {
  SceneOptions so;
  so.duration_s = 9;
  so.noise_px = 0.3;
  so.drop_probability = 0.05;
  so.clock_offset_us = {0, 30'000, -25'000, 41'000};
  const SyntheticRig rig(so);
  const std::string dir = ::testing::TempDir();
  testing::WriteLog(dir + "/clock_det_in.lcm", rig.Events());
  const config::RigConfig cfg = rig.Config(30, 10, /*configure_offsets=*/false);
  std::string out[2];
  for (int i = 0; i < 2; ++i) {
    OracleSolver oracle(&rig);
    ReplayOptions ro;
    ro.log_path = dir + "/clock_det_in.lcm";
    ro.out_log = dir + "/clock_det_out" + std::to_string(i) + ".lcm";
    RunReplay(cfg, ro, &oracle, nullptr);
    std::ifstream in(ro.out_log, std::ios::binary);
    out[i].assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_GT(out[0].size(), 10000u);
  EXPECT_TRUE(out[0] == out[1]);
}

TEST(ClockService, ClockStepOfOneCameraIsDetectedAndReestimated) {
  SceneOptions so;
  so.duration_s = 16;
  so.clock_offset_us = {0, 21'000, -33'000, 14'000};
  so.clock_steps = {{2, 8.0, 45'000}};  // camera 2's host clock steps by 45 ms at 8 s
  const SyntheticRig rig(so);
  config::RigConfig cfg = rig.Config(30, 10, /*configure_offsets=*/true);
  cfg.reconstruct.clock.estimate = true;
  const auto run = RunPipeline(rig, cfg);
  const reconstruct_status_t& last = run->sink.status.back();
  std::vector<int64_t> after = so.clock_offset_us;
  after[2] += 45'000;
  std::printf("clock step: %lld jump(s), final error %.1f us, state %s, rms %.4f px\n",
              static_cast<long long>(last.clock_jumps), MaxRelativeError(last, after), last.clock_state.c_str(),
              run->estimate.rms_px);
  EXPECT_EQ(last.clock_jumps, 1);
  EXPECT_LE(MaxRelativeError(last, after), 100.0);
  EXPECT_EQ(last.clock_camera_state[2], "estimated");
  // Moved at once: the frames after the step are synchronised as well as before.
  EXPECT_LT(run->estimate.rms_px, 0.05);
}

TEST(ClockService, DegenerateMotionIsReportedNotApplied) {
  SceneOptions so;
  so.duration_s = 9;
  so.noise_px = 0.3;
  so.straight_line = true;
  so.clock_offset_us = {0, 30'000, -20'000, 45'000};
  const SyntheticRig rig(so);
  const auto run = RunPipeline(rig, rig.Config(30, 10, /*configure_offsets=*/false));
  const reconstruct_status_t& last = run->sink.status.back();
  EXPECT_GE(last.clock_estimates, 2);
  EXPECT_EQ(last.clock_applied, 0);
  EXPECT_EQ(last.clock_state, "unobservable");
  EXPECT_EQ(last.clock_status, "OFFSETS_UNOBSERVABLE");
  EXPECT_FALSE(last.clock_message.empty());
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(last.clock_offset_us[k], 0.0);
    EXPECT_EQ(last.clock_camera_state[k], "configured");
  }
}

}  // namespace
}  // namespace rigrecon::reconstruct
