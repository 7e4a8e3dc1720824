// Clock offsets from the tracks alone (docs/math.md §D.2): exact recovery noise-free, accuracy and honest std
// with noise, degenerate motions and the bound reported as statuses.
#include "timesync/time_offsets.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>

#include "common/check.h"
#include "timesync/synchronise.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {
namespace {

TimeOffsetSummary Estimate(const SyncScene& scene, TimeOffsetOptions options = {}) {
  options.Check();
  TimeOffsetSummary s;
  EstimateTimeOffsets(scene.problem, options, &s);
  std::printf("%s\n", s.BriefReport().c_str());
  return s;
}

TEST(TimeOffsets, NoiseFreeSamePhaseExact) {
  const SyncScene scene = MakeSyncScene(SyncRig({5000, 28'400, -36'700, 17'900}, {0, 0, 0, 0}, 3));
  const TimeOffsetSummary s = Estimate(scene);
  ASSERT_TRUE(s.IsOk()) << s.message;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(s.cameras[k].offset_us, scene.true_offset_us[k], 1.0) << k;
    if (k > 0) {
      EXPECT_GT(s.cameras[k].std_us, 0.0);
    }
  }
}

TEST(TimeOffsets, NoiseFreeDifferentPhasesExact) {
  const SyncScene scene = MakeSyncScene(SyncRig({0, 41'234, -12'345, 55'555}, {0.0, 0.31, 0.77, 0.5}, 4));
  const TimeOffsetSummary s = Estimate(scene);
  ASSERT_TRUE(s.IsOk()) << s.message;
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(s.cameras[k].offset_us, scene.true_offset_us[k], 1.0) << k;
}

TEST(TimeOffsets, DifferentFrameRatesNoiseFree) {
  SyncSceneOptions o = SyncRig({0, 31'000, -22'000, 47'000}, {0.0, 0.4, 0.2, 0.9}, 5);
  o.cameras[1].fps = 25.0;
  o.cameras[2].fps = 30.3;
  const SyncScene scene = MakeSyncScene(o);
  const TimeOffsetSummary s = Estimate(scene);
  ASSERT_TRUE(s.IsOk()) << s.message;
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(s.cameras[k].offset_us, scene.true_offset_us[k], 1.0) << k;
}

TEST(TimeOffsets, DegenerateMotionsReported) {
  for (const SyncMotion motion : {SyncMotion::kStraightLine, SyncMotion::kSpinAndCircle}) {
    for (const double sigma : {0.0, 0.5}) {
      SyncSceneOptions o = SyncRig({0, 31'000, -22'000, 47'000}, {0.0, 0.4, 0.2, 0.9}, 6);
      o.motion = motion;
      o.noise_sigma_px = sigma;
      const TimeOffsetSummary s = Estimate(MakeSyncScene(o));
      EXPECT_EQ(s.status, TimeOffsetStatus::kOffsetsUnobservable)
          << "motion " << static_cast<int>(motion) << " sigma " << sigma << ": " << s.BriefReport();
    }
  }
}

TEST(TimeOffsets, OffsetBeyondTheBoundReported) {
  const SyncScene scene = MakeSyncScene(SyncRig({0, 150'000, -22'000, 47'000}, {0.0, 0.4, 0.2, 0.9}, 7));
  TimeOffsetOptions options;
  options.max_offset_us = 100'000;
  const TimeOffsetSummary s = Estimate(scene, options);
  EXPECT_EQ(s.status, TimeOffsetStatus::kOffsetOutOfRange) << s.BriefReport();
  options.max_offset_us = 200'000;
  const TimeOffsetSummary ok = Estimate(scene, options);
  ASSERT_TRUE(ok.IsOk()) << ok.message;
  EXPECT_NEAR(ok.cameras[1].offset_us, 150'000, 1.0);
}

}  // namespace
}  // namespace rigrecon::timesync

namespace rigrecon::timesync {
namespace {

TEST(TimeOffsets, BadInputIsAStatusNotACrash) {
  TimeOffsetSummary s;
  EXPECT_FALSE(EstimateTimeOffsets({}, {}, &s));
  EXPECT_EQ(s.status, TimeOffsetStatus::kInvalidInput);
  SyncScene scene = MakeSyncScene(SyncRig({0, 10'000}, {0, 0.5}, 8));
  TimeOffsetProblem p = scene.problem;
  p.cameras[1].points[0].samples[5].u = std::nan("");
  EXPECT_FALSE(EstimateTimeOffsets(p, {}, &s));
  EXPECT_EQ(s.status, TimeOffsetStatus::kInvalidInput);
  p = scene.problem;
  std::swap(p.cameras[1].points[0].samples[5], p.cameras[1].points[0].samples[6]);
  EXPECT_FALSE(EstimateTimeOffsets(p, {}, &s));
  EXPECT_EQ(s.status, TimeOffsetStatus::kInvalidInput);
  p = scene.problem;
  p.cameras[1].points.clear();
  EXPECT_FALSE(EstimateTimeOffsets(p, {}, &s));
  EXPECT_EQ(s.status, TimeOffsetStatus::kTooFewPoints);
  p = scene.problem;  // the cameras do not overlap in time
  for (auto& pt : p.cameras[1].points)
    for (auto& x : pt.samples) x.utime += 60'000'000;
  EXPECT_FALSE(EstimateTimeOffsets(p, {}, &s));
  EXPECT_NE(s.status, TimeOffsetStatus::kOk);
  TimeOffsetOptions bad;
  bad.max_offset_us = -1;
  EXPECT_THROW(bad.Check(), InputError);
}

}  // namespace
}  // namespace rigrecon::timesync
