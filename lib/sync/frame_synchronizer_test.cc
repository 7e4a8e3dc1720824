// FrameSynchronizer: exact interpolated values on a linear track, clock offsets, tolerance, missing points,
// out-of-order and late arrivals, seq restarts and gaps, stalled cameras, bounded buffers.
#include "sync/frame_synchronizer.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "common/check.h"

namespace rigrecon::sync {
namespace {

// A point moving linearly in time: pixel (u, v) = (utime / 1000, 2 * utime / 1000 + 1) on the rig clock, so
// linear interpolation is exact and each expected value is known in closed form.
PointMap Linear(int64_t rig_utime, const std::vector<std::string>& ids = {"0:0"}) {
  PointMap p;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    p[ids[i]] = Eigen::Vector2d(rig_utime / 1000.0 + 100.0 * static_cast<double>(i), 2.0 * rig_utime / 1000.0 + 1.0);
  }
  return p;
}

SyncOptions TwoCameras() {
  SyncOptions o;
  o.cameras = {"cam0", "cam1"};
  o.period_us = 10000;
  o.tolerance_us = 15000;
  o.max_buffer_frames = 16;
  return o;
}

TEST(PointsOfFrame, FiveIdsPerTagInLibapriltagOrder) {
  tag_frame_t f{};
  tag_detection_t d{};
  d.id = 12;
  d.center[0] = 5;
  d.center[1] = 6;
  for (int k = 0; k < 4; ++k) {
    d.corners[k][0] = k;
    d.corners[k][1] = 10 + k;
  }
  f.detections.push_back(d);
  f.num_detections = 1;
  const PointMap p = PointsOfFrame(f);
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p.at("12:0"), Eigen::Vector2d(0, 10));
  EXPECT_EQ(p.at("12:3"), Eigen::Vector2d(3, 13));
  EXPECT_EQ(p.at("12:c"), Eigen::Vector2d(5, 6));
  EXPECT_EQ(PointId(7, -1), "7:c");
  EXPECT_EQ(PointId(7, 2), "7:2");
}

TEST(FrameSynchronizer, InterpolatesBetweenBracketingFramesExactly) {
  FrameSynchronizer s(TwoCameras());
  // cam0 exposes at 1000 + 10000 n, cam1 at 5000 + 10000 n (rig clock, no offsets).
  for (int n = 0; n < 4; ++n) {
    s.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
    s.Add("cam1", 5000 + 10000 * n, n, Linear(5000 + 10000 * n));
  }
  const auto out = s.Poll();
  // Grid starts at 10000 (first grid time at or after the first frame, 1000). cam1's newest is 35000, so
  // 10000, 20000, 30000 are ready; 40000 is not.
  ASSERT_EQ(out.size(), 3u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int64_t t = 10000 * static_cast<int64_t>(i + 1);
    EXPECT_EQ(out[i].utime, t);
    EXPECT_EQ(out[i].num_cameras_present, 2);
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(out[i].points[static_cast<std::size_t>(k)].count("0:0"), 1u);
      const Eigen::Vector2d x = out[i].points[static_cast<std::size_t>(k)].at("0:0");
      EXPECT_NEAR(x.x(), t / 1000.0, 1e-12);
      EXPECT_NEAR(x.y(), 2.0 * t / 1000.0 + 1.0, 1e-12);
    }
    EXPECT_EQ(out[i].newest_exposure_utime, t + 5000);  // cam1's bracket after t
  }
  EXPECT_EQ(s.next_grid_utime(), 40000);
}

TEST(FrameSynchronizer, FrameExactlyOnTheGridIsUsedAsIs) {
  FrameSynchronizer s(TwoCameras());
  s.Add("cam0", 10000, 0, {{"1:0", Eigen::Vector2d(3.5, 4.5)}});
  s.Add("cam1", 10000, 0, {{"1:0", Eigen::Vector2d(7.25, 8.0)}});
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].utime, 10000);
  EXPECT_EQ(out[0].points[0].at("1:0"), Eigen::Vector2d(3.5, 4.5));
  EXPECT_EQ(out[0].points[1].at("1:0"), Eigen::Vector2d(7.25, 8.0));
}

TEST(FrameSynchronizer, SubtractsConfiguredClockOffsets) {
  SyncOptions o = TwoCameras();
  o.clock_offset_us = {{"cam1", 3000}};  // cam1's clock is 3 ms ahead of the rig clock
  FrameSynchronizer s(o);
  for (int n = 0; n < 4; ++n) {
    const int64_t rig0 = 1000 + 10000 * n, rig1 = 5000 + 10000 * n;
    s.Add("cam0", rig0, n, Linear(rig0));
    s.Add("cam1", rig1 + 3000, n, Linear(rig1));  // stamped on its own clock
  }
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(out[1].points[1].at("0:0").x(), 20.0, 1e-12);
  EXPECT_EQ(out[1].newest_exposure_utime, 25000);  // rig clock
  // Without the offset the same stamps give a value 3 px off: the offset matters and is applied.
  FrameSynchronizer wrong(TwoCameras());
  for (int n = 0; n < 4; ++n) {
    wrong.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
    wrong.Add("cam1", 8000 + 10000 * n, n, Linear(5000 + 10000 * n));
  }
  const auto bad = wrong.Poll();
  ASSERT_GE(bad.size(), 2u);
  EXPECT_NEAR(bad[1].points[1].at("0:0").x(), 17.0, 1e-12);
}

// The live clock estimation changes a camera's offset mid-stream: buffered frames move with it, later grid
// times are exact again.
TEST(FrameSynchronizer, SetClockOffsetRestampsBufferedFrames) {
  FrameSynchronizer s(TwoCameras());  // told 0, but cam1's clock is 3 ms ahead
  for (int n = 0; n < 2; ++n) {
    s.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
    s.Add("cam1", 8000 + 10000 * n, n, Linear(5000 + 10000 * n));
  }
  EXPECT_EQ(s.clock_offset_us(1), 0);
  s.SetClockOffset(1, 3000);
  EXPECT_EQ(s.clock_offset_us(1), 3000);
  for (int n = 2; n < 5; ++n) {
    s.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
    s.Add("cam1", 8000 + 10000 * n, n, Linear(5000 + 10000 * n));
  }
  const auto out = s.Poll();
  ASSERT_GE(out.size(), 3u);
  for (const SyncedFrame& f : out) {
    if (f.points[1].empty()) continue;
    EXPECT_NEAR(f.points[1].at("0:0").x(), static_cast<double>(f.utime) / 1000.0, 1e-12) << f.utime;
  }
  EXPECT_EQ(s.stats(1).newest_utime, 45000);  // rig clock with the new offset
}

TEST(FrameSynchronizer, MissingWhenABracketIsBeyondTheTolerance) {
  FrameSynchronizer s(TwoCameras());  // tolerance 15 ms
  // cam0 drops its frames at 11000 and 21000: the bracket of 20000 is (1000, 31000), 19 ms and 11 ms away.
  for (int64_t u : {1000, 31000, 41000}) s.Add("cam0", u, u / 10000, Linear(u));
  for (int n = 0; n < 5; ++n) s.Add("cam1", 5000 + 10000 * n, n, Linear(5000 + 10000 * n));
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 4u);  // 10000 .. 40000 (cam0's newest is 41000, cam1's 45000)
  EXPECT_TRUE(out[0].points[0].empty());   // 10000: brackets 9 ms and 21 ms away
  EXPECT_TRUE(out[1].points[0].empty());   // 20000: 19 ms and 11 ms
  EXPECT_TRUE(out[2].points[0].empty());   // 30000: 29 ms and 1 ms
  ASSERT_FALSE(out[3].points[0].empty());  // 40000: 9 ms and 1 ms
  EXPECT_NEAR(out[3].points[0].at("0:0").x(), 40.0, 1e-12);
  for (const auto& f : out) EXPECT_FALSE(f.points[1].empty());
  EXPECT_EQ(s.stats(0).missing, 3);
}

TEST(FrameSynchronizer, PointsMustBeSeenInBothBrackets) {
  FrameSynchronizer s(TwoCameras());
  s.Add("cam0", 5000, 0, Linear(5000, {"0:0", "0:1"}));
  s.Add("cam0", 15000, 1, Linear(15000, {"0:0", "0:2"}));
  s.Add("cam1", 10000, 0, Linear(10000, {"0:1"}));
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].points[0].size(), 1u);
  EXPECT_NEAR(out[0].points[0].at("0:0").x(), 10.0, 1e-12);
  EXPECT_EQ(out[0].points[1].size(), 1u);
}

TEST(FrameSynchronizer, OutOfOrderArrivalGivesTheSameResult) {
  std::vector<std::pair<int, int64_t>> frames;  // camera, rig utime
  for (int n = 0; n < 30; ++n) {
    frames.push_back({0, 1000 + 10000 * n});
    frames.push_back({1, 4000 + 10000 * n});
  }
  auto run = [](const std::vector<std::pair<int, int64_t>>& order) {
    FrameSynchronizer s(TwoCameras());
    std::vector<SyncedFrame> all;
    for (const auto& [cam, u] : order) {
      s.Add(cam == 0 ? "cam0" : "cam1", u, (u - 1000) / 10000, Linear(u));
      for (auto& f : s.Poll()) all.push_back(std::move(f));
    }
    for (auto& f : s.Flush()) all.push_back(std::move(f));
    return all;
  };
  const auto in_order = run(frames);
  // Swap neighbours of the same camera pairwise (each frame at most one period late).
  auto shuffled = frames;
  for (std::size_t i = 0; i + 2 < shuffled.size(); i += 4) std::swap(shuffled[i], shuffled[i + 2]);
  const auto reordered = run(shuffled);
  ASSERT_EQ(in_order.size(), 29u);  // 10000 .. 290000
  ASSERT_EQ(reordered.size(), in_order.size());
  for (std::size_t i = 0; i < in_order.size(); ++i) {
    EXPECT_EQ(reordered[i].utime, in_order[i].utime);
    ASSERT_EQ(reordered[i].points[0].size(), in_order[i].points[0].size()) << i;
    for (const auto& [id, x] : in_order[i].points[0]) EXPECT_NEAR((reordered[i].points[0].at(id) - x).norm(), 0, 1e-12);
  }
}

TEST(FrameSynchronizer, StalledCameraDoesNotBlockTheRig) {
  SyncOptions o = TwoCameras();
  o.max_delay_us = 20000;
  FrameSynchronizer s(o);
  s.Add("cam1", 1000, 0, Linear(1000));
  s.Add("cam1", 11000, 1, Linear(11000));
  for (int n = 0; n < 6; ++n) s.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
  const auto out = s.Poll();
  // cam0's newest is 51000: grid times up to 31000 - 0 wait: t is emitted when 51000 > t + 20000, t <= 30000.
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].utime, 10000);
  EXPECT_EQ(out[0].num_cameras_present, 2);
  EXPECT_EQ(out[2].utime, 30000);
  EXPECT_EQ(out[2].num_cameras_present, 1);
  EXPECT_TRUE(out[2].points[1].empty());
  EXPECT_EQ(s.stats(1).missing, 2);
}

// A stamp-paced source (file playback, a replayed log) delivers a camera whose clock is ahead by c at rig time
// t + c: with offsets 0 and +30 ms the frames of cam1 arrive 30 ms late, longer than max_delay_us (20 ms); the wait
// grows by the offsets' spread, so cam1 is not dropped. Its cap (max_offset_wait_us) bounds it.
TEST(FrameSynchronizer, WaitGrowsByTheSpreadOfTheClockOffsets) {
  for (const int64_t cap : {int64_t{250'000}, int64_t{0}}) {
    SyncOptions o = TwoCameras();
    o.max_delay_us = 20000;
    o.max_offset_wait_us = cap;
    o.clock_offset_us["cam1"] = 30000;
    FrameSynchronizer s(o);
    EXPECT_EQ(s.wait_us(), 20000 + std::min<int64_t>(30000, cap));
    std::vector<SyncedFrame> out;
    // Message order: cam1's frame of rig time u is stamped u + 30000 and arrives with cam0's frame of u + 30000.
    for (int n = 0; n < 12; ++n) {
      const int64_t u = 1000 + 10000 * n;
      s.Add("cam0", u, n, Linear(u));
      if (u >= 31000) s.Add("cam1", u, n - 3, Linear(u - 30000));
      for (SyncedFrame& f : s.Poll()) out.push_back(std::move(f));
    }
    ASSERT_GE(out.size(), 5u);
    int both = 0;
    for (const SyncedFrame& f : out) both += f.num_cameras_present == 2;
    if (cap >= 30000) {
      EXPECT_EQ(both, static_cast<int>(out.size())) << "every grid time has both cameras";
    } else {
      EXPECT_EQ(both, 0) << "without the growth (cap 0) the wait of 20 ms is too short for cam1's 30 ms";
    }
  }
  SyncOptions bad = TwoCameras();
  bad.max_offset_wait_us = -1;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(FrameSynchronizer, SeqRestartIsANewSessionAndIsNotInterpolatedAcross) {
  FrameSynchronizer s(TwoCameras());
  for (int n = 0; n < 6; ++n) s.Add("cam1", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
  s.Add("cam0", 1000, 41, Linear(1000));
  s.Add("cam0", 11000, 42, Linear(11000));
  s.Add("cam0", 21000, 0, Linear(21000));  // daemon restarted between 11000 and 21000
  s.Add("cam0", 31000, 1, Linear(31000));
  s.Add("cam0", 41000, 3, Linear(41000));  // seq 2 lost
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 4u);  // 10000 .. 40000
  EXPECT_FALSE(out[0].points[0].empty());  // (1000, 11000) same session
  EXPECT_TRUE(out[1].points[0].empty());   // (11000, 21000) across the restart
  EXPECT_FALSE(out[2].points[0].empty());  // (21000, 31000) new session
  EXPECT_NEAR(out[2].points[0].at("0:0").x(), 30.0, 1e-12);
  EXPECT_EQ(s.stats(0).seq_restarts, 1);
  EXPECT_EQ(s.stats(0).seq_gaps, 1);
}

TEST(FrameSynchronizer, TooLateFramesAreCountedAndDropped) {
  FrameSynchronizer s(TwoCameras());
  for (int n = 0; n < 6; ++n) {
    s.Add("cam0", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
    s.Add("cam1", 1000 + 10000 * n, n, Linear(1000 + 10000 * n));
  }
  ASSERT_EQ(s.Poll().size(), 5u);  // up to 50000
  EXPECT_EQ(s.next_grid_utime(), 60000);
  EXPECT_EQ(s.Add("cam0", 2000, 99, Linear(2000)), FrameSynchronizer::AddResult::kTooLate);
  EXPECT_EQ(s.Add("cam0", 51000, 5, Linear(51000)), FrameSynchronizer::AddResult::kDuplicate);
  EXPECT_EQ(s.Add("cam9", 51000, 5, Linear(51000)), FrameSynchronizer::AddResult::kUnknownCamera);
  EXPECT_EQ(s.stats(0).too_late, 1);
  EXPECT_EQ(s.stats(0).duplicates, 1);
  // Only frames that can still bracket 60000 are kept: 51000 (and nothing older than 45000).
  EXPECT_EQ(s.buffered(0), 1u);
}

TEST(FrameSynchronizer, BuffersAreBounded) {
  SyncOptions o = TwoCameras();
  o.max_buffer_frames = 8;
  FrameSynchronizer s(o);
  // cam1 never sends and max_delay is long: nothing is emitted, cam0's buffer must stay bounded.
  s.Add("cam1", 1000, 0, Linear(1000));
  for (int n = 0; n < 1000; ++n) {
    s.Add("cam0", 1000 + 10 * n, n, Linear(1000 + 10 * n));
    ASSERT_LE(s.buffered(0), 8u);
  }
  EXPECT_EQ(s.stats(0).evicted, 1000 - 8);
}

TEST(FrameSynchronizer, GapWithNoDataIsSkipped) {
  FrameSynchronizer s(TwoCameras());
  for (int64_t u : {1000, 11000, 1001000, 1011000}) {
    s.Add("cam0", u, u / 10000, Linear(u));
    s.Add("cam1", u, u / 10000, Linear(u));
  }
  const auto out = s.Poll();
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].utime, 10000);
  EXPECT_EQ(out[1].utime, 1010000);
  // 20000 (brackets 11000 and 1001000), then the jump to 990000 and 1000000 (no frame before them is left):
  // 3 empty grid times instead of walking the 99 of the gap.
  EXPECT_EQ(s.skipped_empty(), 3);
}

TEST(SyncOptions, RejectsBadOptions) {
  SyncOptions o = TwoCameras();
  o.period_us = 0;
  EXPECT_THROW(FrameSynchronizer{o}, InputError);
  o = TwoCameras();
  o.cameras = {"a", "a"};
  EXPECT_THROW(FrameSynchronizer{o}, InputError);
  o = TwoCameras();
  o.cameras.clear();
  EXPECT_THROW(FrameSynchronizer{o}, InputError);
}

}  // namespace
}  // namespace rigrecon::sync
