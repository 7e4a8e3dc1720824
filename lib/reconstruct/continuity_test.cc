// Continuity (MATH A.9): a window solved in a random gauge is mapped back onto the rig estimate exactly, for
// both handedness signs; poses from the accumulated cameras are exact; keyframes spread wider than the last F.
#include "reconstruct/continuity.h"

#include <cmath>
#include <deque>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "planar/perspective_scene.h"
#include "planar/perspective_window.h"
#include "reconstruct/keyframes.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::OracleSolver;
using testing::SceneOptions;
using testing::SyntheticRig;

// Ground truth as a rig model: the true cameras and every object point for every camera.
RigModel TruthModel(const SyntheticRig& rig) { return testing::TruthRigModel(rig); }

// The window mapped onto the reference by the alignment (planar::ApplyGauge).
planar::PlanarMotionSolution Aligned(planar::PlanarMotionSolution w, const planar::PlanarAlignment& al) {
  planar::ApplyGauge(al.gauge, &w);
  return w;
}

io::Observations WindowObservations(const SyntheticRig& rig, int64_t t0, int frames, int64_t dt) {
  return testing::TruthWindowObservations(rig, t0, frames, dt);
}

TEST(Continuity, RandomGaugeWindowsAreMappedBackExactly) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  const RigModel truth = TruthModel(rig);
  OracleSolver oracle(&rig);
  int seen_eps[2] = {0, 0};
  for (int w = 0; w < 12; ++w) {
    const int64_t t0 = so.start_utime + 1'000'000 + 977'777 * w;
    planar::PlanarResult e = oracle.Solve(WindowObservations(rig, t0, 20, 50'000), {});
    ASSERT_TRUE(e.ok());
    e.solution = planar::ToAxisFrame(e.solution);
    const planar::PlanarAlignment al = planar::AlignToReference(e.solution, truth.cameras);
    ASSERT_TRUE(al.ok) << al.message;
    ++seen_eps[al.gauge.eps > 0 ? 0 : 1];
    EXPECT_LT(al.camera_rel_error, 1e-12);
    const planar::PlanarMotionSolution a = Aligned(e.solution, al);
    for (const planar::PlanarCameraSolution& c : a.cameras) {
      const planar::PlanarCameraSolution& g = truth.cameras.at(c.id);
      EXPECT_LT((c.P - g.P).norm(), 1e-9 * g.P.norm()) << c.id;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n)
        EXPECT_LT((c.points.col(static_cast<Eigen::Index>(n)) - *g.FindPoint(c.point_ids[n])).norm(), 1e-10)
            << c.point_ids[n];
    }
    for (std::size_t f = 0; f < a.utimes.size(); ++f) {
      const auto fi = static_cast<Eigen::Index>(f);
      EXPECT_NEAR(std::remainder(a.angle[fi] - rig.Angle(a.utimes[f]), 2 * M_PI), 0, 1e-10);
      EXPECT_LT((a.t.col(fi) - rig.Translation(a.utimes[f])).norm(), 1e-10);
    }
  }
  EXPECT_GT(seen_eps[0], 0);  // both handedness signs occurred
  EXPECT_GT(seen_eps[1], 0);
  EXPECT_LT(oracle.max_self_check_px(), 1e-9);
}

TEST(Continuity, NoCommonCameraIsReportedNotGuessed) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  RigModel truth = TruthModel(rig);
  OracleSolver oracle(&rig);
  planar::PlanarResult e = oracle.Solve(WindowObservations(rig, so.start_utime, 20, 50'000), {});
  for (auto& c : e.solution.cameras) c.id += "_other";
  const planar::PlanarAlignment al = planar::AlignToReference(e.solution, truth.cameras);
  EXPECT_FALSE(al.ok);
  EXPECT_EQ(al.common_cameras, 0);
}

TEST(Continuity, MergingAlignedWindowsKeepsTheTruth) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  OracleSolver oracle(&rig);
  RigModel model;
  for (int w = 0; w < 5; ++w) {
    planar::PlanarResult e = oracle.Solve(WindowObservations(rig, so.start_utime + 500'000 * w, 20, 40'000), {});
    e.solution = planar::ToAxisFrame(e.solution);
    if (model.empty()) {
      MergeIntoRig(e.solution, &model);
    } else {
      const planar::PlanarAlignment al = planar::AlignToReference(e.solution, model.cameras);
      ASSERT_TRUE(al.ok);
      MergeIntoRig(Aligned(e.solution, al), &model);
    }
  }
  EXPECT_EQ(model.windows_merged, 5);
  // The model is the truth in the first window's gauge: aligning it to the truth leaves no residual.
  planar::PlanarMotionSolution as_estimate;
  for (const auto& [id, c] : model.cameras) as_estimate.cameras.push_back(c);
  const planar::PlanarAlignment al = planar::AlignToReference(as_estimate, TruthModel(rig).cameras);
  ASSERT_TRUE(al.ok);
  EXPECT_LT(al.camera_rel_error, 1e-9);
}

TEST(PoseFromCameras, ExactPoseFromTheTrueCameras) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  const RigModel truth = TruthModel(rig);
  std::vector<std::string> ids;
  for (int k = 0; k < 4; ++k) ids.push_back(rig.CameraId(k));
  for (int64_t t : {so.start_utime, so.start_utime + 3'456'789, so.start_utime + 9'000'001}) {
    std::vector<sync::PointMap> obs(4);
    for (int k = 0; k < 4; ++k) {
      for (const auto& [id, s] : rig.object_points()) obs[static_cast<std::size_t>(k)][id] = rig.Project(k, s, t);
    }
    const auto pose = PoseFromCameras(truth, ids, obs, t);
    ASSERT_TRUE(pose);
    EXPECT_NEAR(std::remainder(pose->angle - rig.Angle(t), 2 * M_PI), 0, 1e-10);
    EXPECT_LT((pose->t - rig.Translation(t)).norm(), 1e-10);
    EXPECT_LT(pose->rms_px, 1e-9);
  }
  // Two observations (4 equations for 4 unknowns) are refused: no redundancy.
  std::vector<sync::PointMap> few(4);
  few[0]["0:0"] = rig.Project(0, rig.object_points().at("0:0"), so.start_utime);
  few[1]["0:1"] = rig.Project(1, rig.object_points().at("0:1"), so.start_utime);
  EXPECT_FALSE(PoseFromCameras(truth, ids, few, so.start_utime));
}

TEST(Keyframes, SpreadWiderInAngleThanTheLastFrames) {
  SceneOptions so;
  so.duration_s = 12;
  SyntheticRig rig(so);
  // History: 300 synchronised frames (10 s at 30 Hz) of exact observations.
  std::deque<sync::SyncedFrame> history;
  for (int n = 0; n < 300; ++n) {
    sync::SyncedFrame f;
    f.utime = so.start_utime + n * 33'333;
    f.points.resize(4);
    for (int k = 0; k < 4; ++k) {
      for (const auto& [id, s] : rig.object_points()) {
        if (id[0] == '0' || id[0] == '1') f.points[static_cast<std::size_t>(k)][id] = rig.Project(k, s, f.utime);
      }
    }
    f.num_cameras_present = 4;
    history.push_back(f);
  }
  const int F = 30;
  const KeyframeSelection sel = SelectKeyframes(history, F, 0.9);
  ASSERT_EQ(static_cast<int>(sel.indices.size()), F);
  EXPECT_EQ(sel.indices.back(), 299);  // the newest frame is always in
  auto range = [&](const std::vector<int>& idx) {
    double lo = 1e9, hi = -1e9;
    for (int i : idx) {
      lo = std::min(lo, rig.Angle(history[static_cast<std::size_t>(i)].utime));
      hi = std::max(hi, rig.Angle(history[static_cast<std::size_t>(i)].utime));
    }
    return hi - lo;
  };
  std::vector<int> last;
  for (int i = 300 - F; i < 300; ++i) last.push_back(i);
  const double spread = range(sel.indices), consecutive = range(last);
  EXPECT_GT(spread, 3 * consecutive) << spread << " vs " << consecutive;
  EXPECT_GT(sel.min_spacing_px, 0);
}

// Perspective cameras (docs/math.md §D.3): the pose of every frame is exact from noise-free images of near,
// distorted cameras (the affine approximation alone is pixels off), and merging averages the camera poses.
TEST(Continuity, PerspectivePosesAndMerge) {
  planar::PerspectiveSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 6;
  o.num_frames = 20;
  o.camera_distance = 4.0;
  o.fov_deg = 100;
  o.lens = planar::SceneLens::kMixed;
  const planar::PerspectiveScene scene = planar::MakePerspectiveScene(o);
  const planar::PlanarMotionSolution truth = planar::FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
  RigModel rig;
  MergeIntoRig(truth, &rig);
  std::vector<std::string> ids;
  for (const auto& c : truth.cameras) ids.push_back(c.id);
  double affine_rms = 0;
  for (int f = 0; f < o.num_frames; ++f) {
    std::vector<sync::PointMap> obs;
    for (const auto& c : scene.problem.observations.cameras) {
      sync::PointMap m;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n)
        m[c.point_ids[n]] = Eigen::Vector2d(c.W(f, static_cast<Eigen::Index>(2 * n)), c.W(f, static_cast<Eigen::Index>(2 * n + 1)));
      obs.push_back(m);
    }
    const std::optional<FramePose> p = PoseFromCameras(rig, ids, obs, scene.truth.utimes[static_cast<std::size_t>(f)]);
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(std::remainder(p->angle - scene.truth.angle[f], 2 * M_PI), 0.0, 1e-9);
    EXPECT_LT((p->t - scene.truth.t.col(f)).norm(), 1e-9);
    EXPECT_LT(p->rms_px, 1e-6);
    RigModel affine = rig;  // the same cameras without their perspective part: the affine approximation
    for (auto& [id, c] : affine.cameras) c.perspective.reset();
    affine_rms = std::max(affine_rms, PoseFromCameras(affine, ids, obs, 0)->rms_px);
  }
  EXPECT_GT(affine_rms, 1.0);  // the test can fail: the affine approximation alone is pixels off
  // Merge: a second window with camera 0 yawed by 0.02 rad about its own centre -> the mean (0.01 rad).
  planar::PlanarMotionSolution second = truth;
  Eigen::Matrix4d& T = second.cameras[0].perspective->T_camera_rig;
  const Eigen::Matrix3d R0 = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d C0 = -R0.transpose() * T.topRightCorner<3, 1>();
  const Eigen::Matrix3d dR = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.topLeftCorner<3, 3>() = dR * R0;
  T.topRightCorner<3, 1>() = -dR * R0 * C0;
  MergeIntoRig(second, &rig);
  const Eigen::Matrix4d& M = rig.cameras.at(truth.cameras[0].id).perspective->T_camera_rig;
  const Eigen::Matrix3d Rm = M.topLeftCorner<3, 3>();
  EXPECT_NEAR(Eigen::AngleAxisd(Rm * R0.transpose()).angle(), 0.01, 1e-6);
  EXPECT_LT((-Rm.transpose() * M.topRightCorner<3, 1>() - C0).norm(), 1e-12);
  EXPECT_LT((Rm.transpose() * Rm - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

}  // namespace
}  // namespace rigrecon::reconstruct
