// The published frame of a metric result (refplane_metric_frame.h, docs/math.md §B.14): a result in any
// similarity of the world is put back exactly into the reference's frame, the camera poses come out of P, and
// implausible answers (non-finite, absurdly far, behind a camera) are never OK.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "refplane/refplane_metric_frame.h"
#include "refplane/refplane_reference.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {
namespace {

// The true scene as a metric result in the frame X' = s R X + t (what a metric solve may return before the
// re-gauge, or what the refinement drifts to).
RefPlaneResult ResultInSimilarity(const Scene& scene, double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  RefPlaneResult r;
  r.status = Status::kOk;
  r.frame_kind = FrameKind::kMetric;
  r.reference = scene.reference;
  for (const auto& [id, x] : scene.points) r.points[id] = s * R * x + t;
  for (size_t j = 0; j < scene.cameras.size(); ++j) {
    const SceneCamera& c = scene.cameras[j];
    ViewResult v;
    v.input_index = static_cast<int>(j);
    v.camera = "cam" + std::to_string(j);
    v.center = s * R * c.center_world + t;
    v.H = c.K * c.R_camera_world * R.transpose();
    v.P << v.H, -v.H * v.center;
    v.P *= 0.7;  // P is homogeneous
    r.views.push_back(v);
  }
  return r;
}

std::array<Eigen::Vector3d, 4> ReferenceOf(const Scene& scene) {
  std::array<Eigen::Vector3d, 4> w;
  for (int k = 0; k < 4; ++k) w[k] = scene.points.at(scene.reference[k]);
  return w;
}

Scene TestScene() {
  RandomSceneOptions o;
  o.num_points = 12;
  o.num_views = 5;
  o.seed = 3;
  return RandomScene(o);
}

TEST(RefPlaneMetricFrame, RegaugeRecoversTheReferenceFrameExactly) {
  const Scene scene = TestScene();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  RefPlaneResult r = ResultInSimilarity(scene, 0.37, R, Eigen::Vector3d(4, -1, 2));
  ASSERT_TRUE(RegaugeToReference(ReferenceOf(scene), &r));
  for (const auto& [id, x] : scene.points) EXPECT_LT((r.points.at(id) - x).norm(), 1e-12) << id;
  for (size_t j = 0; j < scene.cameras.size(); ++j) {
    const SceneCamera& c = scene.cameras[j];
    EXPECT_LT((r.views[j].center - c.center_world).norm(), 1e-11) << j;
    const Eigen::Matrix<double, 3, 4> p = c.P();
    EXPECT_LT((r.views[j].P / r.views[j].P(2, 0) * p(2, 0) - p).norm(), 1e-9 * p.norm()) << j;
    // The pose from P.
    const std::optional<Eigen::Matrix4d> T = CameraPose(r, r.views[j]);
    ASSERT_TRUE(T.has_value());
    EXPECT_LT((T->topLeftCorner<3, 3>() - c.R_camera_world).norm(), 1e-12) << j;
    EXPECT_LT((T->topRightCorner<3, 1>() + c.R_camera_world * c.center_world).norm(), 1e-10) << j;
  }
  EXPECT_TRUE(CheckPlausibility(r, scene.views, ReferenceOf(scene)).ok);
  // Not metric, or a missing reference point: unchanged.
  RefPlaneResult projective = r;
  projective.frame_kind = FrameKind::kProjective;
  EXPECT_FALSE(RegaugeToReference(ReferenceOf(scene), &projective));
  EXPECT_FALSE(CameraPose(projective, projective.views[0]).has_value());
  RefPlaneResult missing = r;
  missing.points.erase(scene.reference[2]);
  EXPECT_FALSE(RegaugeToReference(ReferenceOf(scene), &missing));
  // Collinear reconstructed reference points do not fix a frame.
  RefPlaneResult collinear = r;
  for (int k = 0; k < 4; ++k) collinear.points[scene.reference[k]] = Eigen::Vector3d(k, 2.0 * k, 0);
  EXPECT_FALSE(RegaugeToReference(ReferenceOf(scene), &collinear));
}

TEST(RefPlaneMetricFrame, SquareTagFrameIsTheFrameOfSquareReference) {
  // SquareReference's corners in a tag pose T: the frame recovered is T.
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 1, -0.4).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.3, -2, 1.5);
  const std::array<Eigen::Vector3d, 4> w = ReferenceWorldPoints(SquareReference(0.15));
  std::array<Eigen::Vector3d, 4> c;
  for (int k = 0; k < 4; ++k) c[k] = (T * w[k].homogeneous()).head<3>();
  EXPECT_LT((SquareTagFrame(c) - T).norm(), 1e-12);
}

TEST(RefPlaneMetricFrame, RefinementHoldsTheSnappedReference) {
  // A noisy metric solve put into the reference's frame, its corners snapped onto the known square and held there
  // by the refinement: they stay exactly, the rest moves, and the RMS does not grow from the snapped start.
  RandomSceneOptions o;
  o.num_points = 15;
  o.num_views = 6;
  o.noise_px = 0.5;
  o.with_calibration = true;
  o.seed = 5;
  const Scene scene = RandomScene(o);
  RefPlaneOptions so;
  so.metric = true;
  RefPlaneResult r = SolveRefPlane(scene.views, scene.reference, so);
  ASSERT_TRUE(IsRefinable(r)) << r.message;
  const std::array<Eigen::Vector3d, 4> w = ReferenceOf(scene);
  ASSERT_TRUE(RegaugeToReference(w, &r));
  ASSERT_TRUE(SnapToReference(w, &r));
  const RefPlaneResult start = r;
  RefineOptions ro;
  ro.fixed_points.assign(scene.reference.begin(), scene.reference.end());
  const RefineSummary s = RefineRefPlane(scene.views, &r, ro);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_LE(s.rms_after_px, s.rms_before_px);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(r.points.at(scene.reference[k]), w[k]);
  double moved = 0;
  for (const auto& [id, x] : r.points) moved = std::max(moved, (x - start.points.at(id)).norm());
  EXPECT_GT(moved, 1e-6);
  RefPlaneResult projective = start;
  projective.frame_kind = FrameKind::kProjective;
  EXPECT_FALSE(SnapToReference(w, &projective));
}

TEST(RefPlaneMetricFrame, ImplausibleAnswersAreNeverOk) {
  const Scene scene = TestScene();
  const std::array<Eigen::Vector3d, 4> w = ReferenceOf(scene);
  const RefPlaneResult good = ResultInSimilarity(scene, 1.0, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());

  RefPlaneResult nan = good;
  nan.points.begin()->second.x() = std::numeric_limits<double>::quiet_NaN();
  Plausibility p = DemoteImplausible(scene.views, w, &nan);
  EXPECT_FALSE(p.ok);
  EXPECT_FALSE(p.finite);
  EXPECT_EQ(nan.status, Status::kNumericalFailure);

  RefPlaneResult far = good;
  far.points.rbegin()->second *= 1e5;
  p = DemoteImplausible(scene.views, w, &far);
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(p.finite);
  EXPECT_EQ(far.status, Status::kIllConditioned);
  EXPECT_NE(far.message.find(far.points.rbegin()->first), std::string::npos) << far.message;

  // A point mirrored through a camera's centre: in the image at the same place, but behind the camera.
  RefPlaneResult behind = good;
  const std::string id = scene.views[0].points.rbegin()->first;
  const Eigen::Vector3d c = behind.views[0].center;
  behind.points[id] = c - (behind.points.at(id) - c);
  p = DemoteImplausible(scene.views, w, &behind);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(behind.status, Status::kIllConditioned);
  EXPECT_NE(behind.message.find("behind camera cam0"), std::string::npos) << behind.message;

  // Already not OK: the status stays (a non-OK status is honest already).
  RefPlaneResult critical = behind;
  critical.status = Status::kCriticalConfiguration;
  critical.message.clear();
  DemoteImplausible(scene.views, w, &critical);
  EXPECT_EQ(critical.status, Status::kCriticalConfiguration);

  RefPlaneResult fine = good;
  EXPECT_TRUE(DemoteImplausible(scene.views, w, &fine).ok);
  EXPECT_EQ(fine.status, Status::kOk);
}

}  // namespace
}  // namespace rigrecon::refplane
