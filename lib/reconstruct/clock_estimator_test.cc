// ClockEstimator (clock_estimator.h, docs/math.md §D.4) fed the tag frames of the service's synthetic rig
// directly (every due estimate inline): offsets the estimator is not told are found and applied, degenerate
// motion is reported and not applied, a camera's clock step is detected, moved at once and re-estimated.
#include "reconstruct/clock_estimator.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::SceneOptions;
using testing::SyntheticRig;

struct Fed {
  std::vector<ClockDecision> decisions;
  std::vector<int64_t> decision_utime;     // µs since the start (rig clock) at each decision
  std::vector<std::pair<int, int64_t>> moved;  // Observe's provisional moves: camera, new offset
};

// Feeds `frames` (arrival order) and runs every due estimate inline.
Fed Feed(const std::vector<tag_frame_t>& frames, int64_t start_utime, ClockEstimator* est) {
  Fed fed;
  for (const tag_frame_t& f : frames) {
    const int k = std::stoi(f.camera_id.substr(3));
    if (const auto m = est->Observe(k, f.utime, f.seq, sync::PointsOfFrame(f))) fed.moved.emplace_back(k, *m);
    if (!est->Due()) continue;
    auto job = est->Prepare();
    if (!job) continue;
    ClockEstimator::Execute(job.get());
    std::printf("%5.2f s: %s\n", static_cast<double>(f.utime - start_utime) * 1e-6, job->summary.BriefReport().c_str());
    fed.decisions.push_back(est->Complete(*job, true));
    fed.decision_utime.push_back(f.utime - start_utime);
  }
  return fed;
}

ClockEstimator MakeEstimator(const SyntheticRig& rig, config::ClockEstimationConfig c = {}) {
  const config::RigConfig cfg = rig.Config(30, 10, /*configure_offsets=*/false);
  std::vector<std::string> ids;
  for (const auto& cam : cfg.cameras) ids.push_back(cam.id);
  c.Check();
  return ClockEstimator(c, ids, std::vector<int64_t>(ids.size(), 0), {cfg.tags.object_ids.begin(), cfg.tags.object_ids.end()});
}

// Offsets relative to camera 0 (the reference keeps its configured offset, 0 here).
double RelativeError(const ClockEstimator& est, const SceneOptions& so, std::size_t k) {
  const auto& cams = est.cameras();
  return static_cast<double>(cams[k].offset_us - cams[0].offset_us) -
         static_cast<double>(so.clock_offset_us[k] - so.clock_offset_us[0]);
}

TEST(ClockEstimator, NoiseFreeOffsetsFoundAndApplied) {
  SceneOptions so;
  so.duration_s = 10;
  so.clock_offset_us = {5'000, 28'000, -36'000, 17'000};
  const SyntheticRig rig(so);
  ClockEstimator est = MakeEstimator(rig);
  const Fed fed = Feed(rig.frames(), so.start_utime, &est);
  ASSERT_GE(fed.decisions.size(), 2u);
  EXPECT_EQ(est.applied(), 1);  // once, then confirmed (the corrections are 0)
  EXPECT_EQ(est.state(), "applied");
  EXPECT_EQ(est.last_status(), "OK");
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_LE(std::abs(RelativeError(est, so, k)), 2.0) << k;  // µs (offsets are integers)
    EXPECT_GT(est.cameras()[k].offset_std_us, 0.0);
    EXPECT_LT(est.cameras()[k].offset_std_us, 20.0);
    EXPECT_EQ(est.cameras()[k].state, "estimated");
  }
  EXPECT_EQ(est.cameras()[0].state, "reference");
  EXPECT_EQ(est.cameras()[0].offset_us, 0);  // the reference defines the rig clock
  EXPECT_TRUE(fed.moved.empty());
}

TEST(ClockEstimator, NoisyWithinOneMillisecondWithinTenSeconds) {
  SceneOptions so;
  so.duration_s = 10;
  so.noise_px = 0.5;
  so.drop_probability = 0.1;
  so.seed = 7;
  so.clock_offset_us = {-12'000, 41'000, 3'000, -52'000};
  const SyntheticRig rig(so);
  ClockEstimator est = MakeEstimator(rig);
  const Fed fed = Feed(rig.frames(), so.start_utime, &est);
  EXPECT_GE(est.applied(), 1);
  for (std::size_t k = 1; k < 4; ++k) {
    const double err = RelativeError(est, so, k);
    std::printf("cam%zu: error %.1f us, std %.1f us\n", k, err, est.cameras()[k].offset_std_us);
    EXPECT_LE(std::abs(err), 1000.0) << k;
    EXPECT_LE(std::abs(err), 4 * est.cameras()[k].offset_std_us + 50.0) << k;  // honest std (50 µs: rounding)
  }
}

TEST(ClockEstimator, DegenerateMotionReportedNotApplied) {
  for (const double noise : {0.0, 0.5}) {
    SceneOptions so;
    so.duration_s = 8;
    so.noise_px = noise;
    so.straight_line = true;
    so.clock_offset_us = {0, 30'000, -20'000, 45'000};
    const SyntheticRig rig(so);
    ClockEstimator est = MakeEstimator(rig);
    const Fed fed = Feed(rig.frames(), so.start_utime, &est);
    ASSERT_GE(fed.decisions.size(), 2u);
    EXPECT_EQ(est.applied(), 0) << noise;
    EXPECT_EQ(est.state(), "unobservable") << noise;
    EXPECT_EQ(est.last_status(), "OFFSETS_UNOBSERVABLE") << noise;
    for (const auto& c : est.cameras()) {
      EXPECT_EQ(c.offset_us, 0) << c.id;       // the configured offsets stay
      EXPECT_EQ(c.state, "configured") << c.id;
    }
    for (const auto& d : fed.decisions) EXPECT_TRUE(d.new_offsets.empty());
  }
}

// Camera 2's host clock steps forward by kStep at `step_s` (its frames keep their seq).
constexpr int64_t kStep = 45'000;
SceneOptions ClockStepScene(double duration_s, double step_s) {
  SceneOptions so;
  so.duration_s = duration_s;
  so.clock_offset_us = {0, 21'000, -33'000, 14'000};
  so.clock_steps = {{2, step_s, kStep}};
  return so;
}

TEST(ClockEstimator, ClockStepIsDetectedMovedAndReestimated) {
  SceneOptions so = ClockStepScene(16, 8.0);
  const SyntheticRig rig(so);
  ClockEstimator est = MakeEstimator(rig);
  const Fed fed = Feed(rig.frames(), so.start_utime, &est);
  ASSERT_EQ(fed.moved.size(), 1u);
  EXPECT_EQ(fed.moved[0].first, 2);
  EXPECT_EQ(est.jumps(), 1);
  EXPECT_EQ(est.cameras()[2].jumps, 1);
  so.clock_offset_us[2] += kStep;  // the truth after the step
  // The provisional move is the step up to the frame-interval rounding, before any new estimate.
  EXPECT_NEAR(static_cast<double>(fed.moved[0].second) - static_cast<double>(so.clock_offset_us[2] - so.clock_offset_us[0]),
              0.0, 2.0);
  EXPECT_EQ(est.state(), "applied");  // re-estimated from the samples after the step
  EXPECT_EQ(est.cameras()[2].state, "estimated");
  for (std::size_t k = 1; k < 4; ++k) EXPECT_LE(std::abs(RelativeError(est, so, k)), 5.0) << k;
}

// Schedule (docs/math.md §D.5): every period_us until an estimate is applied or confirmed, then every
// verified_period_us; a clock step brings the next estimate forward again.
TEST(ClockEstimator, VerifiedOffsetsAreWatchedLessOften) {
  SceneOptions so = ClockStepScene(40, 24.0);
  const SyntheticRig rig(so);
  config::ClockEstimationConfig c;
  c.period_us = 2'000'000;
  c.verified_period_us = 8'000'000;
  ClockEstimator est = MakeEstimator(rig, c);
  const Fed fed = Feed(rig.frames(), so.start_utime, &est);
  ASSERT_GE(fed.decisions.size(), 4u);
  const auto& t = fed.decision_utime;
  // 3.5 s: the first estimate (unobservable yet), 5.5 s: applied, 7.5 s: prepared before that one completed.
  EXPECT_LE(t[0], 4'000'000);  // once min_history_us of samples are held
  EXPECT_NEAR(static_cast<double>(t[1] - t[0]), 2e6, 1e5);  // period_us until verified
  EXPECT_NEAR(static_cast<double>(t[2] - t[1]), 2e6, 1e5);
  int verified_gaps = 0;
  for (std::size_t i = 3; i < t.size() && t[i] < 24'000'000; ++i, ++verified_gaps)
    EXPECT_NEAR(static_cast<double>(t[i] - t[i - 1]), 8e6, 1e5) << i;  // then verified_period_us
  EXPECT_GE(verified_gaps, 1);
  // After the step at 24 s: the camera is re-estimated within min_history_us + period_us, not 8 s later.
  std::size_t after = 0;
  while (after < t.size() && t[after] < 24'000'000) ++after;
  ASSERT_LT(after, t.size());
  EXPECT_LE(t[after] - 24'000'000, c.min_history_us + c.period_us + 100'000);
  EXPECT_EQ(est.cameras()[2].state, "estimated");
  so.clock_offset_us[2] += kStep;
  for (std::size_t k = 1; k < 4; ++k) EXPECT_LE(std::abs(RelativeError(est, so, k)), 5.0) << k;
  EXPECT_LE(t.size(), 9u);  // about 19 at period_us throughout
}

TEST(ClockEstimator, DisabledEstimatesNothing) {
  SceneOptions so;
  so.duration_s = 6;
  so.clock_offset_us = {0, 30'000, 0, 0};
  const SyntheticRig rig(so);
  config::ClockEstimationConfig c;
  c.estimate = false;
  ClockEstimator est = MakeEstimator(rig, c);
  const Fed fed = Feed(rig.frames(), so.start_utime, &est);
  EXPECT_TRUE(fed.decisions.empty());
  EXPECT_EQ(est.state(), "disabled");
  EXPECT_EQ(est.cameras()[1].offset_us, 0);
}

}  // namespace
}  // namespace rigrecon::reconstruct
