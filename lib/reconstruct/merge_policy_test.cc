// The merge gate (merge_policy.h): each branch of the policy on exact windows in a random gauge (oracle) against
// the true rig: first window, merge (published in the rig frame), RMS gate, camera gate, re-anchoring, and a
// window with no camera in common.
#include "reconstruct/merge_policy.h"

#include <cmath>

#include <gtest/gtest.h>

#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::SyntheticRig;

class MergePolicyTest : public ::testing::Test {
 protected:
  MergePolicyTest() : rig_(Options()), oracle_(&rig_) {}
  static testing::SceneOptions Options() {
    testing::SceneOptions so;
    so.duration_s = 1;
    return so;
  }
  // An exact window (oracle, random gauge) in its axis frame with the given RMS.
  planar::PlanarResult Window(int w, double rms_px) {
    planar::PlanarResult e =
        oracle_.Solve(testing::TruthWindowObservations(rig_, rig_.options().start_utime + 977'777 * w, 20, 50'000), {});
    EXPECT_TRUE(e.ok());
    e.solution = planar::ToAxisFrame(e.solution);
    e.rms_px = rms_px;
    return e;
  }
  AccumulatedRig Truth(double rms_px, int merged) {
    AccumulatedRig r{testing::TruthRigModel(rig_), rms_px};
    r.model.windows_merged = merged;
    return r;
  }
  // The published window is in the true frame.
  void ExpectInTruthFrame(const planar::PlanarResult& r) {
    const planar::PlanarMotionSolution& p = r.solution;
    ASSERT_FALSE(p.utimes.empty());
    for (std::size_t f = 0; f < p.utimes.size(); ++f) {
      const auto fi = static_cast<Eigen::Index>(f);
      EXPECT_NEAR(std::remainder(p.angle[fi] - rig_.Angle(p.utimes[f]), 2 * M_PI), 0, 1e-9);
      EXPECT_LT((p.t.col(fi) - rig_.Translation(p.utimes[f])).norm(), 1e-9);
    }
  }
  SyntheticRig rig_;
  testing::OracleSolver oracle_;
  MergePolicy policy_;
};

TEST_F(MergePolicyTest, FirstWindowDefinesTheRigFrame) {
  AccumulatedRig rig;
  const planar::PlanarResult e = Window(1, 0.5);
  const MergeDecision d = DecideMerge(e, rig, policy_);
  EXPECT_EQ(d.action, MergeAction::kFirst);
  EXPECT_TRUE(d.merges());
  EXPECT_EQ(d.note, "");
  ApplyMerge(d, &rig);
  EXPECT_EQ(rig.model.windows_merged, 1);
  EXPECT_EQ(rig.model.cameras.size(), static_cast<std::size_t>(rig_.options().num_cameras));
  EXPECT_DOUBLE_EQ(rig.rms_px, 0.5);
}

TEST_F(MergePolicyTest, GoodWindowIsAlignedAndMergedAsRunningMean) {
  AccumulatedRig rig = Truth(0.5, 4);
  const MergeDecision d = DecideMerge(Window(2, 0.3), rig, policy_);
  ASSERT_EQ(d.action, MergeAction::kMerge) << d.note;
  ExpectInTruthFrame(d.published);
  ApplyMerge(d, &rig);
  EXPECT_EQ(rig.model.windows_merged, 5);
  EXPECT_NEAR(rig.rms_px, (0.5 * 4 + 0.3) / 5, 1e-15);
}

TEST_F(MergePolicyTest, LargeRmsIsPublishedAlignedButNotMerged) {
  AccumulatedRig rig = Truth(0.5, 4);
  const MergeDecision d = DecideMerge(Window(3, 6.0), rig, policy_);
  EXPECT_EQ(d.action, MergeAction::kRejectRms);
  EXPECT_FALSE(d.merges());
  EXPECT_NE(d.note.find("not merged: reprojection RMS"), std::string::npos) << d.note;
  ExpectInTruthFrame(d.published);
  ApplyMerge(d, &rig);
  EXPECT_EQ(rig.model.windows_merged, 4);
  EXPECT_DOUBLE_EQ(rig.rms_px, 0.5);
}

TEST_F(MergePolicyTest, CameraGateAppliesOnlyOnceEnoughWindowsAreMerged) {
  AccumulatedRig rig = Truth(0.5, 3);
  rig.model.cameras.at("cam1").P.leftCols<3>() *= 2.0;  // a camera the window contradicts by ~50 %
  const planar::PlanarResult e = Window(4, 0.5);
  const MergeDecision gated = DecideMerge(e, rig, policy_);
  EXPECT_EQ(gated.action, MergeAction::kRejectCameras);
  EXPECT_NE(gated.note.find("cameras differ"), std::string::npos) << gated.note;
  rig.model.windows_merged = 2;  // below merge_min_windows_for_gate: merged anyway
  EXPECT_EQ(DecideMerge(e, rig, policy_).action, MergeAction::kMerge);
}

TEST_F(MergePolicyTest, MuchBetterWindowReplacesAnEstimateAboveTheNoiseFloor) {
  AccumulatedRig rig = Truth(2.0, 7);
  const MergeDecision d = DecideMerge(Window(5, 0.4), rig, policy_);  // 0.4 < 0.25 x 2.0
  ASSERT_EQ(d.action, MergeAction::kReanchor);
  ExpectInTruthFrame(d.published);  // in the rig frame: the frame is kept
  ApplyMerge(d, &rig);
  EXPECT_EQ(rig.model.windows_merged, 8);
  EXPECT_DOUBLE_EQ(rig.rms_px, 0.4);
  // An estimate at the noise floor is never replaced.
  AccumulatedRig floor = Truth(0.15, 7);
  EXPECT_EQ(DecideMerge(Window(5, 0.01), floor, policy_).action, MergeAction::kMerge);
}

TEST_F(MergePolicyTest, NoCommonCameraIsNotAligned) {
  AccumulatedRig rig = Truth(0.5, 4);
  std::map<std::string, planar::PlanarCameraSolution> renamed;
  for (auto [id, c] : rig.model.cameras) {
    c.id = "other_" + id;
    renamed[c.id] = c;
  }
  rig.model.cameras = renamed;
  const planar::PlanarResult e = Window(6, 0.5);
  const MergeDecision d = DecideMerge(e, rig, policy_);
  EXPECT_EQ(d.action, MergeAction::kNotAligned);
  EXPECT_NE(d.note.find("published in its own gauge"), std::string::npos) << d.note;
  EXPECT_EQ(d.published.solution.angle, e.solution.angle);
  EXPECT_STREQ(MergeActionName(d.action), "not_aligned");
}

}  // namespace
}  // namespace rigrecon::reconstruct
