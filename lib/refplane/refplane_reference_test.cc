// Metric mode from a reference of known geometry (refplane_reference.h): any quadrilateral, checked against the
// images; the near-plane points stay finite; a view that sees only the reference keeps its pose; rms_px leaves
// the reference out. Noise-free scenes are exact in the world frame (no alignment: the gauge is the reference).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "common/check.h"
#include "refplane/refplane_reference.h"
#include "refplane/refplane_scene.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {
namespace {

const std::array<std::string, 4> kQuad = {"q:0", "q:1", "q:2", "q:3"};
// A general (non-square, non-rectangular) quadrilateral on z = 0.
const ReferenceGeometry kQuadXy = {Eigen::Vector2d(-2.0, -1.0), Eigen::Vector2d(1.5, -1.4), Eigen::Vector2d(2.3, 1.8),
                                   Eigen::Vector2d(-0.8, 1.1)};

std::map<std::string, Eigen::Vector3d> Points() {
  std::map<std::string, Eigen::Vector3d> pts;
  for (int k = 0; k < 4; ++k) pts[kQuad[k]] << kQuadXy[k], 0.0;
  const double off[][3] = {{0.3, 0.2, 1.0}, {-1.2, 0.8, 1.6}, {1.1, -0.9, 0.7}, {0.0, 1.5, 2.2}, {-1.6, -1.3, 1.2},
                           {1.8, 1.2, 1.9}, {0.6, -1.7, 2.4}, {-0.4, -0.2, 0.5}};
  for (int i = 0; i < 8; ++i) pts["p:" + std::to_string(i)] = Eigen::Vector3d(off[i][0], off[i][1], off[i][2]);
  return pts;
}

std::vector<Eigen::Vector3d> Centers() {
  return {{10, 2, 6}, {-8, 6, 7}, {3, -11, 5}, {-6, -7, 8}, {9, 8, 4}};
}

// Views with K (the scene's) and R from the declared geometry.
std::vector<View> Calibrated(const Scene& s, const std::array<std::string, 4>& ids, const ReferenceGeometry& g,
                             ReferenceCalibration* cal) {
  std::vector<View> views = s.views;
  for (size_t j = 0; j < views.size(); ++j) views[j].K = s.cameras[j].K;
  *cal = CalibrateFromReference(&views, ids, g);
  return views;
}

RefPlaneOptions MetricOptions(const ReferenceGeometry& g) {
  RefPlaneOptions o;
  o.metric = true;
  o.reference_world = ReferenceWorldPoints(g);
  return o;
}

double MaxPointError(const Scene& s, const RefPlaneResult& r) {
  double e = 0;
  for (const auto& [id, x] : r.points) e = std::max(e, (x - s.points.at(id)).norm());
  for (const ViewResult& v : r.views) e = std::max(e, (v.center - s.cameras[v.input_index].center_world).norm());
  return e;
}

TEST(RefPlaneReference, NonSquareReferenceNoiseFreeIsExact) {
  const Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1));
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, kQuad, kQuadXy, &cal);
  ASSERT_TRUE(cal.ok) << cal.message;
  EXPECT_EQ(cal.views_with_pose, 5);
  EXPECT_LT(cal.median_inconsistency, 1e-9);
  for (size_t j = 0; j < views.size(); ++j)
    EXPECT_LT((*views[j].R_camera_world - s.cameras[j].R_camera_world).norm(), 1e-9);
  const RefPlaneResult r = SolveRefPlane(views, kQuad, MetricOptions(kQuadXy));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.frame_kind, FrameKind::kMetric);
  EXPECT_EQ(r.points.size(), s.points.size());
  EXPECT_LT(MaxPointError(s, r), 1e-8);
  EXPECT_LT(r.rms_px, 1e-8);
}

TEST(RefPlaneReference, ScaledDeclarationScalesTheReconstruction) {
  // A similarity of the true shape is consistent (the images cannot see the scale): the result is scaled.
  const Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1));
  ReferenceGeometry g2 = kQuadXy;
  for (auto& x : g2) x *= 2;
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, kQuad, g2, &cal);
  ASSERT_TRUE(cal.ok) << cal.message;
  const RefPlaneResult r = SolveRefPlane(views, kQuad, MetricOptions(g2));
  ASSERT_TRUE(r.ok()) << r.message;
  for (const auto& [id, x] : r.points) EXPECT_LT((x - 2 * s.points.at(id)).norm(), 1e-8) << id;
}

TEST(RefPlaneReference, ContradictedGeometryIsAnErrorNamingTheReference) {
  const Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1));
  ReferenceCalibration cal;
  std::vector<View> views = Calibrated(s, kQuad, SquareReference(2.0), &cal);  // declared a square: it is not
  EXPECT_FALSE(cal.ok);
  EXPECT_NE(cal.message.find("q:0,q:1,q:2,q:3"), std::string::npos) << cal.message;
  EXPECT_NE(cal.message.find("contradict"), std::string::npos) << cal.message;
  EXPECT_GT(cal.median_inconsistency, 10.0);  // px: the shape error, not noise
  // Corner order swapped (1 <-> 3): also contradicted.
  ReferenceGeometry swapped = kQuadXy;
  std::swap(swapped[1], swapped[3]);
  Calibrated(s, kQuad, swapped, &cal);
  EXPECT_FALSE(cal.ok) << cal.median_inconsistency;
  EXPECT_GT(cal.median_inconsistency, 10.0);
  // Stretched along x: 20 % is refused; 5 % leaves 0.7 px noise-free (the tilt of a near-affine view absorbs
  // most of it), measurable but under the default 2 px.
  ReferenceGeometry stretched = kQuadXy;
  for (auto& x : stretched) x[0] *= 1.2;
  Calibrated(s, kQuad, stretched, &cal);
  EXPECT_FALSE(cal.ok) << cal.median_inconsistency;
  stretched = kQuadXy;
  for (auto& x : stretched) x[0] *= 1.05;
  Calibrated(s, kQuad, stretched, &cal);
  EXPECT_GT(cal.median_inconsistency, 0.3);
  EXPECT_FALSE(CalibrateFromReference(&views, kQuad, stretched, 0.3).ok);
}

TEST(RefPlaneReference, NoisyConsistentGeometryPasses) {
  const Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1), {}, 1.0, 3);
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, kQuad, kQuadXy, &cal);
  EXPECT_TRUE(cal.ok) << cal.message;
  // 2 residual dof of 8 per view: expected RMS per corner 0.71 sigma (docs/math.md §B.12).
  EXPECT_GT(cal.median_inconsistency, 0.2);
  EXPECT_LT(cal.median_inconsistency, 1.5);
  const RefPlaneResult r = SolveRefPlane(views, kQuad, MetricOptions(kQuadXy));
  EXPECT_TRUE(r.ok()) << r.message;
  // Points and centres (the centres, ~12 units away, carry the larger error) at 1 px, f = 1000.
  EXPECT_LT(MaxPointError(s, r), 0.2);
}

TEST(RefPlaneReference, NearPlanePointsStayFiniteInMetricMode) {
  const Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1));
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, kQuad, kQuadXy, &cal);
  RefPlaneOptions o = MetricOptions(kQuadXy);
  o.near_plane = NearPlaneMode::kFixedCount;
  o.near_plane_count = 3;
  const RefPlaneResult r = SolveRefPlane(views, kQuad, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.excluded_points.size(), 3u);
  EXPECT_TRUE(r.plane_points.empty());
  for (const std::string& id : r.excluded_points) {
    ASSERT_TRUE(r.points.count(id)) << id << " not finite";
    EXPECT_LT((r.points.at(id) - s.points.at(id)).norm(), 1e-8) << id;
  }
}

TEST(RefPlaneReference, ReferenceOnlyViewKeptWithItsPose) {
  std::vector<Eigen::Vector3d> centers = Centers();
  centers.push_back({-2, 10, 9});
  std::vector<std::vector<std::string>> vis(centers.size());
  for (size_t j = 0; j + 1 < centers.size(); ++j)
    for (const auto& [id, x] : Points())
      if (id.rfind("p:", 0) == 0) vis[j].push_back(id);
  // SceneFromGeometry adds its own reference square ref:0..3 (+-3 on z = 0) to every view: the last view sees
  // only that square. Declared as the measured quadrilateral it is.
  const Scene s = SceneFromGeometry(Points(), centers, Eigen::Vector3d(0, 0, 1), vis);
  const ReferenceGeometry sq = {Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, -3), Eigen::Vector2d(3, 3), Eigen::Vector2d(-3, 3)};
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, s.reference, sq, &cal);
  ASSERT_TRUE(cal.ok) << cal.message;
  ASSERT_EQ(views.back().points.size(), 4u);
  const RefPlaneResult r = SolveRefPlane(views, s.reference, MetricOptions(sq));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.dropped_views.empty());
  ASSERT_EQ(r.views.size(), centers.size());
  EXPECT_LT((r.views.back().center - centers.back()).norm(), 1e-8);
  EXPECT_LT(MaxPointError(s, r), 1e-8);
}

TEST(RefPlaneReference, RmsLeavesTheReferenceOutInMetricMode) {
  Scene s = SceneFromGeometry(Points(), Centers(), Eigen::Vector3d(0, 0, 1), {}, 0.5, 9);
  ReferenceCalibration cal;
  const std::vector<View> views = Calibrated(s, kQuad, kQuadXy, &cal);
  const RefPlaneResult r = SolveRefPlane(views, kQuad, MetricOptions(kQuadXy));
  ASSERT_FALSE(r.views.empty()) << r.message;
  double sum = 0;
  int cnt = 0;
  for (const ViewResult& v : r.views)
    for (const auto& [id, x] : views[v.input_index].points) {
      if (id.rfind("q:", 0) == 0) continue;
      const Eigen::Vector3d y = v.P * r.points.at(id).homogeneous();
      sum += (y.head<2>() / y[2] - x).squaredNorm();
      ++cnt;
    }
  EXPECT_NEAR(r.rms_px, std::sqrt(sum / cnt), 1e-9);
  EXPECT_NEAR(ReprojectionRms(r, views), r.rms_px, 1e-9);
}

TEST(RefPlaneReference, ParseGeometry) {
  const ReferenceGeometry g = ParseReferenceGeometry("0,0, 0.2,0,0.2,0.1,0,0.1");
  EXPECT_EQ(g[2], Eigen::Vector2d(0.2, 0.1));
  EXPECT_THROW(ParseReferenceGeometry("0,0,1"), InputError);
  EXPECT_THROW(ParseReferenceGeometry("0,0,1,1,2,x,3,3"), InputError);
}

}  // namespace
}  // namespace rigrecon::refplane
