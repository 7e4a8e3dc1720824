// A log played twice into one service (tools/rigrecon-replay run again): the second play starts a new
// reconstruction that is as good as the first, instead of being dropped as time_backwards; the latency of a
// replayed log is measured on the log's clock. And InputTimeline's own rules.
#include "reconstruct/input_timeline.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/check.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

TEST(InputTimeline, RestartOnlyWhenTimeGoesBackByMoreThanTheThreshold) {
  InputTimeline t({1'000'000, 5'000'000, 5});
  EXPECT_FALSE(t.Observe(10'000'000, 10'005'000));
  EXPECT_FALSE(t.Observe(9'500'000, 10'010'000));  // late by 0.5 s: not a restart (the validator's business)
  EXPECT_FALSE(t.Observe(20'000'000, 20'005'000));
  EXPECT_EQ(t.clock_offset_us(), 0);  // live frames: lag 5 ms
  // One stray old frame (or a forged one) is not a restart; the current timeline goes on.
  EXPECT_FALSE(t.Observe(1'000, 20'011'000));
  EXPECT_FALSE(t.Observe(20'033'000, 20'038'000));
  EXPECT_EQ(t.restarts(), 0);
  // Five in a row are.
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(t.Observe(18'900'000 + 33'000 * i, 20'100'000 + 33'000 * i));
  EXPECT_TRUE(t.Observe(18'900'000 + 33'000 * 4, 20'100'000 + 33'000 * 4));
  EXPECT_EQ(t.restarts(), 1);
  EXPECT_EQ(t.last_jump_us(), 20'033'000 - 19'032'000);
  EXPECT_EQ(t.newest_utime(), 19'032'000);
  EXPECT_THROW(InputTimeline({0, 0}), InputError);
}

TEST(InputTimeline, ReplayedClockIsTheSmallestLag) {
  InputTimeline t({1'000'000, 5'000'000});
  const int64_t day = 86'400'000'000;
  t.Observe(1'000'000, 1'000'000 + day + 9'000);
  t.Observe(1'033'000, 1'033'000 + day + 4'000);
  t.Observe(1'066'000, 1'066'000 + day + 7'000);
  EXPECT_EQ(t.clock_offset_us(), day + 4'000);
}

struct TwoPlays {
  MemorySink sink;
  ReconstructorStats stats;
  PlanarEstimate estimate;
  int64_t time_backwards = 0;
};

// Plays the scene's events `plays` times in a row on a service clock `lag_us` ahead of the scene's.
TwoPlays Play(const testing::SyntheticRig& rig, int plays, int64_t lag_us) {
  TwoPlays out;
  testing::OracleSolver oracle(&rig);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  Reconstructor rec(rig.Config(30, 10), opt, &oracle, nullptr, &out.sink, [&now] { return now; });
  rec.Attach(&router);
  std::vector<Event> events;
  const auto once = rig.Events();
  const int64_t length = once.back().timestamp - once.front().timestamp + 1'000'000;
  for (int p = 0; p < plays; ++p) {
    for (const auto& e : once) events.push_back({e.timestamp + lag_us + p * length, e.channel, e.data});
  }
  ReplayEvents(events, &router, &rec, &now);
  out.stats = rec.stats();
  out.estimate = rec.RigEstimate();
  for (const auto& [reason, n] : router.counters().Snapshot(false)) {
    if (reason == "time_backwards") out.time_backwards = n;
  }
  return out;
}

TEST(Reconstructor, SecondPlayOfALogStartsANewReconstruction) {
  testing::SceneOptions so;
  so.duration_s = 5;
  testing::SyntheticRig rig(so);
  const TwoPlays one = Play(rig, 1, 0), two = Play(rig, 2, 0);
  ASSERT_GT(one.stats.windows_ok, 5);
  EXPECT_LE(two.time_backwards, 4);  // the frames that confirm the restart (InputTimelineOptions::confirm_frames)
  // The second play solves as many windows as the first (a new reconstruction), ...
  EXPECT_GE(two.stats.windows_ok, 2 * one.stats.windows_ok - 1);
  // ... and the rig estimate at the end holds one play's trajectory, not two interleaved.
  // (less the synchronised frame or two whose camera frames confirmed the restart and were rejected).
  EXPECT_LE(two.estimate.utimes.size(), one.estimate.utimes.size());
  EXPECT_GE(two.estimate.utimes.size() + 2, one.estimate.utimes.size());
  for (std::size_t f = 1; f < two.estimate.utimes.size(); ++f) EXPECT_GT(two.estimate.utimes[f], two.estimate.utimes[f - 1]);
  EXPECT_LT(two.estimate.rms_px, 0.05);
}

TEST(Reconstructor, LatencyOfAReplayedLogIsOnTheLogsClock) {
  testing::SceneOptions so;
  so.duration_s = 4;
  testing::SyntheticRig rig(so);
  const int64_t week = 7 * 86'400'000'000LL;
  const TwoPlays r = Play(rig, 1, week);  // a log recorded a week ago, played now
  ASSERT_FALSE(r.sink.planar.empty());
  for (const auto& m : r.sink.planar) {
    EXPECT_GE(m.latency_ms, 0);
    EXPECT_LT(m.latency_ms, 100);  // the scene's transport delay is 5 ms; a week would be 6e8 ms
  }
  ASSERT_FALSE(r.sink.status.empty());
  EXPECT_LT(r.sink.status.back().latency_ms_p99, 100);
}

}  // namespace
}  // namespace rigrecon::reconstruct
