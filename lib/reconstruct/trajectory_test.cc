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

}  // namespace
}  // namespace rigrecon::reconstruct
