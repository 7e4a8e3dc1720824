// Issue 14 item 6: configured values and frame times that made the synchroniser step one period at a time
// across a gap of years (the service spun, ignoring SIGTERM). Every grid time the synchroniser visits must be
// bounded by the frames it has, not by the distance between them.
#include <gtest/gtest.h>

#include "common/check.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::sync {
namespace {

PointMap OnePoint() { return {{"0:0", Eigen::Vector2d(1, 2)}}; }

SyncOptions Rig(int64_t offset1) {
  SyncOptions o;
  o.cameras = {"cam0", "cam1"};
  o.period_us = 33333;
  o.tolerance_us = 40000;
  o.clock_offset_us = {{"cam1", offset1}};
  return o;
}

// Grid times visited (emitted or skipped as empty) after feeding `frames` frames per camera.
int64_t Visited(const FrameSynchronizer& s) { return s.emitted() + s.skipped_empty(); }

TEST(HostileSync, OneFrameFromYearsAgoDoesNotMakeTheGridWalkToNow) {
  // One datagram with utime = 1 (with clock_offset_us 1e15, now refused, it was 31 years before the others;
  // utime 1 alone is 54 years before them).
  FrameSynchronizer s(Rig(0));
  const int64_t now = 1'700'000'000'000'000;
  s.Add("cam1", 1, 0, OnePoint());
  for (int n = 0; n < 60; ++n) {
    s.Add("cam0", now + n * 33333, n, OnePoint());
    s.Poll();
  }
  EXPECT_LT(Visited(s), 200);
  EXPECT_GT(s.next_grid_utime(), now - 1'000'000);
}

TEST(HostileSync, HugeOffsetsAndTimesNeitherOverflowNorSpin) {
  for (int64_t offset : {SyncOptions::kMaxClockOffsetUs, -SyncOptions::kMaxClockOffsetUs}) {
    FrameSynchronizer s(Rig(offset));
    for (int n = 0; n < 30; ++n) {
      s.Add("cam0", 1'700'000'000'000'000 + n * 33333, n, OnePoint());
      s.Add("cam1", 1'700'000'000'000'000 + n * 33333, n, OnePoint());
      s.Add("cam1", INT64_MAX - n, n, OnePoint());
      s.Add("cam0", INT64_MIN + n, n, OnePoint());
      s.Poll();
    }
    s.Flush();
    EXPECT_LT(Visited(s), 200) << offset;
  }
}

TEST(HostileSync, AFarFutureFrameThatWasEvictedLeavesNoGapToStepAcross) {
  SyncOptions o = Rig(0);
  o.max_buffer_frames = 4;
  FrameSynchronizer s(o);
  const int64_t t0 = 1'700'000'000'000'000;
  s.Add("cam0", t0, 0, OnePoint());
  s.Add("cam1", t0, 0, OnePoint());
  s.Poll();
  s.Add("cam1", t0 + 86'400'000'000, 1, OnePoint());  // a day ahead
  // cam1's buffer overflows with out-of-order frames behind it: the far frame is the newest, so it stays; an
  // evicting buffer of cam0 then holds nothing after the grid either way. Whatever happens, the number of
  // grid times visited stays bounded by the frames, not by the day between them.
  for (int n = 1; n < 40; ++n) {
    s.Add("cam0", t0 + n * 33333, n, OnePoint());
    s.Poll();
  }
  EXPECT_LT(Visited(s), 200);
}

TEST(HostileSync, PeriodAndToleranceAreBounded) {
  SyncOptions o = Rig(0);
  o.period_us = 1;
  EXPECT_THROW(FrameSynchronizer{o}, InputError);
  o.period_us = 33333;
  o.tolerance_us = int64_t{1} << 62;
  EXPECT_THROW(FrameSynchronizer{o}, InputError);
  o.tolerance_us = 40000;
  for (int64_t offset : {int64_t{9'000'000'000'000'000'000}, int64_t{1'000'000'000'000'000}}) {
    o.clock_offset_us = {{"cam1", offset}};
    EXPECT_THROW(FrameSynchronizer{o}, InputError) << offset;
  }
}

}  // namespace
}  // namespace rigrecon::sync
