// SlidingWindow: a window is due once F frames are held and then every S frames; the history is bounded; the
// window's keyframes are F distinct history frames, the newest always among them, spread wider than the last F.
#include "reconstruct/sliding_window.h"

#include <gtest/gtest.h>

#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

sync::SyncedFrame Frame(int64_t utime) {
  sync::SyncedFrame f;
  f.utime = utime;
  f.points.resize(1);
  return f;
}

TEST(SlidingWindow, DueAtFThenEveryS) {
  SlidingWindow w({/*window=*/20, /*step=*/5, /*history=*/50, /*keyframe_min_coverage=*/0.8});
  std::vector<int> due;
  for (int i = 1; i <= 40; ++i) {
    if (w.Add(Frame(i * 1000))) {
      due.push_back(i);
      w.Take();
    }
  }
  EXPECT_EQ(due, (std::vector<int>{20, 25, 30, 35, 40}));
  EXPECT_FALSE(w.Pending());
  w.Add(Frame(41'000));
  EXPECT_TRUE(w.Pending());  // one frame since the last window: the end of input still solves it
  EXPECT_EQ(w.fill(), 20);
}

TEST(SlidingWindow, NotDueBeforeAFullWindowAndHistoryBounded) {
  SlidingWindow w({20, 1, 30, 0.8});
  for (int i = 1; i < 20; ++i) EXPECT_FALSE(w.Add(Frame(i)));
  EXPECT_FALSE(w.Pending());
  EXPECT_EQ(w.fill(), 19);
  EXPECT_TRUE(w.Add(Frame(20)));
  for (int i = 21; i <= 100; ++i) w.Add(Frame(i));
  EXPECT_EQ(w.history().size(), 30u);
  EXPECT_EQ(w.history().front().utime, 71);
  EXPECT_EQ(w.newest().utime, 100);
}

TEST(SlidingWindow, KeyframesSpreadOverTheHistory) {
  testing::SceneOptions so;
  so.duration_s = 1;
  const testing::SyntheticRig rig(so);
  SlidingWindow w({20, 10, 200, 0.8});
  bool due = false;
  for (sync::SyncedFrame& f : testing::TruthSyncedFrames(rig, so.start_utime, 200, 33'333)) due = w.Add(std::move(f));
  ASSERT_TRUE(due);
  const KeyframeSelection sel = w.Take();
  ASSERT_EQ(sel.indices.size(), 20u);
  EXPECT_TRUE(std::is_sorted(sel.indices.begin(), sel.indices.end()));
  EXPECT_EQ(std::adjacent_find(sel.indices.begin(), sel.indices.end()), sel.indices.end());
  EXPECT_EQ(sel.indices.back(), 199);  // the newest frame: the window is current
  EXPECT_LT(sel.indices.front(), 199 - 20);  // not the last F consecutive frames
  EXPECT_GT(sel.min_spacing_px, 0.0);
  EXPECT_FALSE(w.Pending());
}

}  // namespace
}  // namespace rigrecon::reconstruct
