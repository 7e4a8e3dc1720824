// Trajectory: exact poses from the true cameras for every frame, each frame once, memory bounded.
#include "reconstruct/trajectory.h"

#include <cmath>

#include <gtest/gtest.h>

#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

TEST(Trajectory, ExactPosesEachFrameOnceBounded) {
  testing::SceneOptions so;
  so.duration_s = 1;
  const testing::SyntheticRig rig(so);
  const RigModel truth = testing::TruthRigModel(rig);
  std::vector<std::string> cams;
  for (int k = 0; k < so.num_cameras; ++k) cams.push_back(rig.CameraId(k));
  const std::deque<sync::SyncedFrame> h = testing::TruthSyncedFrames(rig, so.start_utime, 30, 33'333);

  Trajectory all;
  EXPECT_EQ(all.rms_px(), 0.0);
  all.Extend({h.begin(), h.begin() + 10}, truth, cams);
  all.Extend(h, truth, cams);  // the first 10 again: not repeated
  ASSERT_EQ(all.poses().size(), 30u);
  for (const FramePose& p : all.poses()) {
    EXPECT_NEAR(std::remainder(p.angle - rig.Angle(p.utime), 2 * M_PI), 0, 1e-9);
    EXPECT_LT((p.t - rig.Translation(p.utime)).norm(), 1e-9);
  }
  EXPECT_EQ(all.poses().front().utime, h.front().utime);
  EXPECT_LT(all.rms_px(), 1e-9);

  Trajectory bounded(5);
  bounded.Extend(h, truth, cams);
  EXPECT_LE(bounded.poses().size(), 10u);
  EXPECT_EQ(bounded.poses().back().utime, h.back().utime);

  Trajectory none;
  none.Extend(h, RigModel{}, cams);  // no cameras yet: no poses, but the frames are spent
  EXPECT_TRUE(none.poses().empty());
}

// Poses made with a wrong estimate, then re-posed with the right one where the history still has the frames:
// those exact, the older ones kept as they were, and rms_px() over the poses as they now are.
TEST(Trajectory, ReposeReplacesThePosesTheHistoryHolds) {
  testing::SceneOptions so;
  so.duration_s = 1;
  const testing::SyntheticRig rig(so);
  const RigModel truth = testing::TruthRigModel(rig);
  RigModel wrong = truth;
  wrong.cameras.begin()->second.P(0, 3) += 2.0;  // one camera's image shifted by 2 px
  std::vector<std::string> cams;
  for (int k = 0; k < so.num_cameras; ++k) cams.push_back(rig.CameraId(k));
  const std::deque<sync::SyncedFrame> h = testing::TruthSyncedFrames(rig, so.start_utime, 30, 33'333);

  Trajectory t;
  t.Extend(h, wrong, cams);
  ASSERT_EQ(t.poses().size(), 30u);
  const std::vector<FramePose> before = t.poses();
  const double rms_before = t.rms_px();
  EXPECT_GT(rms_before, 0.1);
  EXPECT_GT((before[29].t - rig.Translation(before[29].utime)).norm(), 1e-6);

  const std::deque<sync::SyncedFrame> held(h.begin() + 10, h.end());  // the history has lost the first 10
  EXPECT_EQ(t.Repose(held, truth, cams), 20);
  ASSERT_EQ(t.poses().size(), 30u);
  double sq = 0, n = 0;
  for (std::size_t i = 0; i < 30; ++i) {
    const FramePose& p = t.poses()[i];
    EXPECT_EQ(p.utime, before[i].utime);
    if (i < 10) {
      EXPECT_EQ(p.angle, before[i].angle);
      EXPECT_EQ(p.t, before[i].t);
    } else {
      EXPECT_NEAR(std::remainder(p.angle - rig.Angle(p.utime), 2 * M_PI), 0, 1e-9);
      EXPECT_LT((p.t - rig.Translation(p.utime)).norm(), 1e-9);
      EXPECT_LT(p.rms_px, 1e-9);
    }
    sq += p.rms_px * p.rms_px * p.num_points;
    n += p.num_points;
  }
  EXPECT_NEAR(t.rms_px(), std::sqrt(sq / n), 1e-12);
  EXPECT_LT(t.rms_px(), 0.7 * rms_before);

  EXPECT_EQ(t.Repose({}, truth, cams), 0);                 // nothing held: nothing changes
  EXPECT_EQ(t.Repose(held, RigModel{}, cams), 0);          // no cameras: every pose kept
  EXPECT_NEAR(t.rms_px(), std::sqrt(sq / n), 1e-12);
}

}  // namespace
}  // namespace rigrecon::reconstruct
