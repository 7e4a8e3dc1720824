// solver_inputs.h: the planar observations keep per camera exactly the object points seen in every keyframe
// and name the cameras left without; the warm start reproduces the true poses from the true cameras; the
// reference-plane views average the static tags and carry the object points of the chosen keyframes.
#include "reconstruct/solver_inputs.h"

#include <cmath>

#include <gtest/gtest.h>

#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

sync::SyncedFrame Frame(int64_t utime, std::vector<sync::PointMap> points) {
  sync::SyncedFrame f;
  f.utime = utime;
  f.points = std::move(points);
  return f;
}

WindowContext Context() {
  WindowContext c;
  c.camera_ids = {"a", "b", "c"};
  c.object_tags = {1};
  c.static_tags = {10, 20};
  c.image_size["a"] = {640, 480};
  return c;
}

TEST(SolverInputs, TagOf) {
  EXPECT_EQ(TagOf("12:3"), 12);
  EXPECT_EQ(TagOf("7:c"), 7);
  EXPECT_EQ(TagOf("x:1"), -1);
}

TEST(SolverInputs, PlanarKeepsPointsSeenInEveryKeyframe) {
  const Eigen::Vector2d x(1, 2);
  std::deque<sync::SyncedFrame> h;
  // Camera a sees 1:0 always and 1:1 not in frame 1; camera b sees only static tags; camera c nothing.
  h.push_back(Frame(100, {{{"1:0", x}, {"1:1", x}, {"10:0", x}}, {{"10:0", x}}, {}}));
  h.push_back(Frame(200, {{{"1:0", x}, {"10:0", x}}, {{"10:0", x}}, {}}));
  h.push_back(Frame(300, {{{"1:0", 2 * x}, {"1:1", x}}, {{"10:0", x}}, {}}));
  const PlanarInput in = PlanarObservations(h, {0, 2}, Context());
  ASSERT_EQ(in.obs.cameras.size(), 1u);
  EXPECT_EQ(in.obs.cameras[0].id, "a");
  EXPECT_EQ(in.obs.cameras[0].width, 640);
  ASSERT_EQ(in.obs.frames.size(), 2u);  // keyframes 0 and 2: both 1:0 and 1:1 seen
  EXPECT_EQ(in.obs.frames[1].utime, 300);
  EXPECT_EQ(in.obs.frames[1].points.size(), 2u);
  EXPECT_EQ(in.obs.frames[1].points.at("1:0"), 2 * x);
  EXPECT_EQ(in.missing, (std::vector<std::string>{"b", "c"}));
  EXPECT_EQ(in.key_utimes, (std::vector<int64_t>{100, 300}));
  const PlanarInput all = PlanarObservations(h, {0, 1, 2}, Context());
  ASSERT_EQ(all.obs.frames.size(), 3u);
  EXPECT_EQ(all.obs.frames[0].points.size(), 1u);  // 1:1 is missing in frame 1: dropped for every frame
}

TEST(SolverInputs, WarmStartGivesTheTruePosesFromTheTrueCameras) {
  testing::SceneOptions so;
  so.duration_s = 1;
  const testing::SyntheticRig rig(so);
  const std::deque<sync::SyncedFrame> h = testing::TruthSyncedFrames(rig, so.start_utime + 100'000, 5, 100'000);
  WindowContext c;
  for (int k = 0; k < so.num_cameras; ++k) c.camera_ids.push_back(rig.CameraId(k));
  EXPECT_FALSE(WarmStartFromRig(RigModel{}, h, {0, 2, 4}, c));
  const std::optional<planar::PlanarMotionSolution> init =
      WarmStartFromRig(testing::TruthRigModel(rig), h, {0, 2, 4}, c);
  ASSERT_TRUE(init);
  ASSERT_EQ(init->utimes.size(), 3u);
  EXPECT_EQ(init->cameras.size(), static_cast<std::size_t>(so.num_cameras));
  for (std::size_t i = 0; i < 3; ++i) {
    const auto fi = static_cast<Eigen::Index>(i);
    EXPECT_NEAR(std::remainder(init->angle[fi] - rig.Angle(init->utimes[i]), 2 * M_PI), 0, 1e-9);
    EXPECT_LT((init->t.col(fi) - rig.Translation(init->utimes[i])).norm(), 1e-9);
  }
}

TEST(SolverInputs, RefplaneViewsAverageStaticTagsAndNameObjectPoints) {
  std::vector<sync::PointMap> f0(3), f1(3), f2(3);
  for (int c = 0; c < 4; ++c) {
    const std::string id = sync::PointId(20, c);
    f0[0][id] = Eigen::Vector2d(c, 0);
    f1[0][id] = Eigen::Vector2d(c, 2);
    f2[0][id] = Eigen::Vector2d(c, 4);
    f0[1][id] = Eigen::Vector2d(c, 1);  // camera b sees the reference in frame 0 only
  }
  f2[1]["1:0"] = Eigen::Vector2d(5, 5);
  f0[0]["1:0"] = Eigen::Vector2d(7, 7);
  f1[0]["1:0"] = Eigen::Vector2d(8, 8);
  f2[0]["1:0"] = Eigen::Vector2d(9, 9);
  f2[2]["10:0"] = Eigen::Vector2d(3, 3);  // camera c: no reference tag -> no view
  std::deque<sync::SyncedFrame> h{Frame(100, f0), Frame(200, f1), Frame(300, f2)};
  const RefplaneInput in = RefplaneObservations(h, {0, 1, 2}, Context(), 20, 2);
  EXPECT_EQ(in.reference, (std::vector<std::string>{"20:0", "20:1", "20:2", "20:3"}));
  ASSERT_EQ(in.obs.frames.size(), 2u);
  const io::ObservationFrame& a = in.obs.frames[0];
  EXPECT_EQ(a.camera, "a");
  EXPECT_EQ(a.utime, 300);
  EXPECT_EQ(a.points.at("20:1"), Eigen::Vector2d(1, 2));  // mean of the three keyframes
  EXPECT_EQ(a.points.at("1:0@100"), Eigen::Vector2d(7, 7));  // object points of the first and last keyframe
  EXPECT_EQ(a.points.at("1:0@300"), Eigen::Vector2d(9, 9));
  EXPECT_EQ(a.points.count("1:0@200"), 0u);
  EXPECT_EQ(in.obs.frames[1].points.at("1:0@300"), Eigen::Vector2d(5, 5));
  EXPECT_EQ(RefplaneObservations(h, {0, 1, 2}, Context(), 20, 0).obs.frames[0].points.size(), 4u);
}

}  // namespace
}  // namespace rigrecon::reconstruct
