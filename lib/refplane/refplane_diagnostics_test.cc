// Degenerate and insufficient inputs return their status (Sec 5, docs/math.md §B.10), points on the reference plane
// (B.5), the normalisations of B.6, and the sparse solver's symbolic-analysis cache.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_null_space.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {
namespace {

double ProjectiveError(const Scene& scene, const RefPlaneResult& r) {
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> tp, ec, tc;
  for (const auto& [id, x] : r.points) {
    ep.push_back(x.homogeneous());
    tp.push_back(scene.points.at(id));
  }
  for (const auto& [id, x] : r.plane_points) {
    ep.push_back((Eigen::Vector4d() << x, 0.0).finished());
    tp.push_back(scene.points.at(id));
  }
  for (const ViewResult& v : r.views) {
    ec.push_back(v.center);
    tc.push_back(scene.cameras[v.input_index].center_world);
  }
  return AlignProjective(ep, tp, ec, tc).max_rel;
}

Scene Random(int n, int m, uint64_t seed) {
  RandomSceneOptions so;
  so.num_points = n;
  so.num_views = m;
  so.seed = seed;
  return RandomScene(so);
}

RefPlaneOptions NoExclusion() {
  RefPlaneOptions o;
  o.near_plane = NearPlaneMode::kNone;
  return o;
}

TEST(RefPlaneStatus, OptionsCheckRejectsBadValues) {
  RefPlaneOptions o;
  o.rank_tolerance = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.parallax_max_views = 1;
  EXPECT_THROW(RefPlaneSolver{o}, InputError);
  EXPECT_NO_THROW(RefPlaneOptions{}.Check());
}

TEST(RefPlaneStatus, TooFewViews) {
  Scene s = Random(10, 3, 1);
  s.views.resize(1);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  EXPECT_EQ(r.status, Status::kTooFewViews) << r.message;
  EXPECT_STREQ(r.status_name(), "TOO_FEW_VIEWS");
  EXPECT_EQ(SolveRefPlane({}, s.reference).status, Status::kTooFewViews);
}

TEST(RefPlaneStatus, TooFewPoints) {
  Scene s = Random(1, 4, 2);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  EXPECT_EQ(r.status, Status::kTooFewPoints) << r.message;
}

TEST(RefPlaneStatus, MissingReferenceFailsOrDropsTheView) {
  Scene s = Random(12, 5, 3);
  s.views[2].points.erase("ref:1");
  RefPlaneOptions fail;
  fail.missing_reference = MissingReferencePolicy::kFail;
  EXPECT_EQ(SolveRefPlane(s.views, s.reference, fail).status, Status::kMissingReference);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.dropped_views, std::vector<int>{2});
  EXPECT_EQ(r.num_views_used, 4);
  EXPECT_LE(ProjectiveError(s, r), 1e-9);
  // Metric mode: a view without K or R is a missing reference too.
  RefPlaneOptions metric = fail;
  metric.metric = true;
  EXPECT_EQ(SolveRefPlane(s.views, s.reference, metric).status, Status::kMissingReference);
}

TEST(RefPlaneStatus, DegenerateReference) {
  Scene s = Random(12, 4, 4);
  const Eigen::Vector2d a = s.views[1].points.at("ref:0"), b = s.views[1].points.at("ref:1");
  s.views[1].points["ref:2"] = a + 2.0 * (b - a);  // three reference points collinear
  EXPECT_EQ(SolveRefPlane(s.views, s.reference).status, Status::kDegenerateReference);
}

TEST(RefPlaneStatus, InsufficientVisibilityOfEq27) {
  // The paper's visibility matrix (27): view 1 sees points 1,2; view 2 sees 1-5; view 3 sees 3,4,5.
  // Generic rank 19 < 20 = 3(5+3) - 4.
  std::map<std::string, Eigen::Vector3d> pts;
  for (int i = 1; i <= 5; ++i) pts["p:" + std::to_string(i)] = Eigen::Vector3d(0.3 * i - 1, 0.5 * (i % 3) - 0.4, 1 + 0.2 * i);
  const std::vector<Eigen::Vector3d> centers = {{10, 1, 6}, {-3, 9, 7}, {-8, -6, 5}};
  const std::vector<std::vector<std::string>> vis = {{"p:1", "p:2"}, {"p:1", "p:2", "p:3", "p:4", "p:5"}, {"p:3", "p:4", "p:5"}};
  const Scene s = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1), vis);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  EXPECT_EQ(r.status, Status::kInsufficientVisibility) << r.message;
  EXPECT_EQ(r.visibility_rank, 19);
  EXPECT_EQ(r.visibility_dofs, 20);
  // Add point 1 to view 3: now sufficient, and exact.
  std::vector<std::vector<std::string>> vis2 = vis;
  vis2[2].push_back("p:1");
  const Scene s2 = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1), vis2);
  const RefPlaneResult r2 = SolveRefPlane(s2.views, s2.reference, NoExclusion());
  ASSERT_TRUE(r2.ok()) << r2.message;
  EXPECT_EQ(r2.visibility_rank, 20);
  EXPECT_LE(ProjectiveError(s2, r2), 1e-9);
}

TEST(RefPlaneStatus, InsufficientVisibilityWithoutPruning) {
  // A view that sees a single point leaves its centre on a line: generic rank deficient.
  Scene s = Random(8, 4, 5);
  auto& v = s.views[3].points;
  for (auto it = v.begin(); it != v.end();) {
    if (it->first != "p:0" && it->first.rfind("ref:", 0) != 0) it = v.erase(it); else ++it;
  }
  RefPlaneOptions o = NoExclusion();
  o.prune_underconstrained = false;
  EXPECT_EQ(SolveRefPlane(s.views, s.reference, o).status, Status::kInsufficientVisibility);
  const RefPlaneResult pruned = SolveRefPlane(s.views, s.reference, NoExclusion());
  ASSERT_TRUE(pruned.ok()) << pruned.message;
  EXPECT_EQ(pruned.dropped_views, std::vector<int>{3});
}

TEST(RefPlaneStatus, CriticalTheorem1TwoPointsTwoViewsCoplanarWithCentres) {
  // Points and centres in the plane x = 0.4 (not the reference plane): rank 7 < 8.
  const std::map<std::string, Eigen::Vector3d> pts = {{"p:0", {0.4, -1, 1}}, {"p:1", {0.4, 1.2, 2}}};
  const std::vector<Eigen::Vector3d> centers = {{0.4, -9, 6}, {0.4, 8, 7}};
  const Scene s = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1));
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  EXPECT_EQ(r.status, Status::kCriticalConfiguration) << r.message;
  EXPECT_EQ(r.null_space_dimension, 5);
  EXPECT_NE(r.message.find("Thm 1"), std::string::npos) << r.message;
}

TEST(RefPlaneStatus, CriticalTheorem3bCentresOnALineThroughAPoint) {
  Scene base = Random(10, 5, 6);
  std::map<std::string, Eigen::Vector3d> pts;
  for (const auto& [id, x] : base.points)
    if (id.rfind("p:", 0) == 0) pts[id] = x;
  const Eigen::Vector3d p0 = pts.at("p:0"), dir = Eigen::Vector3d(0.6, -0.5, 0.62).normalized();
  std::vector<Eigen::Vector3d> centers;
  for (double t : {8.0, 10.0, 12.5, 15.0, 18.0}) centers.push_back(p0 + t * dir);
  const Scene s = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1));
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  EXPECT_EQ(r.status, Status::kCriticalConfiguration) << r.message;
  EXPECT_NE(r.message.find("Thm 3 b"), std::string::npos) << r.message;
  // With noise the same configuration is ill-conditioned, never OK.
  const Scene noisy = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1), {}, 0.5, 7);
  const RefPlaneResult rn = SolveRefPlane(noisy.views, noisy.reference, NoExclusion());
  EXPECT_NE(rn.status, Status::kOk) << rn.singular_value_ratio;
  EXPECT_EQ(rn.status, Status::kIllConditioned);
  EXPECT_LT(rn.singular_value_ratio, 3.0);
}

TEST(RefPlaneStatus, CriticalTheorem3cPointsOnALineThroughACentre) {
  const Eigen::Vector3d c0(9, 3, 6), target(0, 0, 1);
  std::map<std::string, Eigen::Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts["p:" + std::to_string(i)] = c0 + (9.0 + 0.5 * i) * (target - c0).normalized() +
                                                             Eigen::Vector3d(0, 0, 0);
  const std::vector<Eigen::Vector3d> centers = {c0, {-8, 5, 7}, {2, -10, 5}, {-6, -7, 8}};
  const Scene s = SceneFromGeometry(pts, centers, target);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  EXPECT_EQ(r.status, Status::kCriticalConfiguration) << r.message;
  EXPECT_NE(r.message.find("Thm 3 c"), std::string::npos) << r.message;
}

TEST(RefPlaneStatus, AllPointsAndCentresCoplanarIsNotCriticalForLargerSets) {
  // B.10: n = 10, m = 6 in one plane is NOT critical (the paper leaves case (a) open for n, m > 2).
  std::map<std::string, Eigen::Vector3d> pts;
  const Eigen::Vector3d nrm = Eigen::Vector3d(1, 0.2, 0.1).normalized();
  const Eigen::Vector3d u = nrm.cross(Eigen::Vector3d::UnitZ()).normalized(), w = nrm.cross(u);
  const Eigen::Vector3d o(0.2, 0.1, 1.5);
  for (int i = 0; i < 10; ++i) pts["p:" + std::to_string(i)] = o + 1.5 * std::cos(i * 0.7) * u + 0.8 * std::sin(i * 1.3) * w;
  std::vector<Eigen::Vector3d> centers;
  for (int j = 0; j < 6; ++j) centers.push_back(o + 10.0 * std::cos(j * 1.05) * u + (5 + 2 * std::sin(j * 1.05)) * w);
  const Scene s = SceneFromGeometry(pts, centers, o);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  ASSERT_TRUE(r.ok()) << r.status_name() << " " << r.message;
  EXPECT_LE(ProjectiveError(s, r), 1e-9);
}

Scene WithPointsOnThePlane(int on_plane, double noise, uint64_t seed) {
  Scene base = Random(15, 6, seed);
  std::map<std::string, Eigen::Vector3d> pts;
  for (const auto& [id, x] : base.points)
    if (id.rfind("p:", 0) == 0) pts[id] = x;
  for (int k = 0; k < on_plane; ++k) pts["z:" + std::to_string(k)] = Eigen::Vector3d(-2.4 + 0.6 * k, 1.5 - 0.35 * k * k, 0);
  std::vector<Eigen::Vector3d> centers;
  for (const auto& c : base.cameras) centers.push_back(c.center_world);
  return SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1), {}, noise, seed);
}

TEST(RefPlaneNearPlane, PointsOnThePlaneAddNullVectorsWithoutExclusion) {
  const Scene s = WithPointsOnThePlane(3, 0, 8);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, NoExclusion());
  EXPECT_EQ(r.status, Status::kCriticalConfiguration) << r.message;
  // Eq 18: one null vector per on-plane point, and the true solution is no longer a null vector (3 + 3, not the
  // 4 + 3 of docs/math.md §B.5).
  EXPECT_EQ(r.null_space_dimension, 3 + 3);
  EXPECT_NE(r.message.find("no parallax"), std::string::npos) << r.message;
  // A single on-plane point leaves the generic dimension 4 but a spurious solution: still not OK.
  const Scene one = WithPointsOnThePlane(1, 0, 8);
  const RefPlaneResult r1 = SolveRefPlane(one.views, one.reference, NoExclusion());
  EXPECT_EQ(r1.status, Status::kCriticalConfiguration) << r1.message;
  EXPECT_EQ(r1.null_space_dimension, 4);
}

TEST(RefPlaneNearPlane, IterativeThresholdAndTriangulationExcludeAndRecoverThem) {
  const Scene s = WithPointsOnThePlane(4, 0, 9);
  struct Case {
    NearPlaneMode mode;
    OffPlaneReconstruction off;
  };
  for (const Case c : {Case{NearPlaneMode::kIterative, OffPlaneReconstruction::kEq17},
                       Case{NearPlaneMode::kThreshold, OffPlaneReconstruction::kEq17},
                       Case{NearPlaneMode::kIterative, OffPlaneReconstruction::kTriangulate}}) {
    RefPlaneOptions o;
    o.near_plane = c.mode;
    o.off_plane = c.off;
    const RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_EQ(r.excluded_points, (std::vector<std::string>{"z:0", "z:1", "z:2", "z:3"}));
    for (const auto& id : r.excluded_points) EXPECT_TRUE(r.plane_points.count(id)) << id;
    EXPECT_LE(ProjectiveError(s, r), 1e-9);
    EXPECT_LE(r.rms_px, 1e-6);
  }
  RefPlaneOptions fixed;
  fixed.near_plane = NearPlaneMode::kFixedCount;
  fixed.near_plane_count = 4;
  EXPECT_EQ(SolveRefPlane(s.views, s.reference, fixed).excluded_points.size(), 4u);
}

TEST(RefPlaneNearPlane, NoisyOnPlanePointsAreExcludedAndTheRestIsAccurate) {
  const Scene s = WithPointsOnThePlane(5, 0.3, 10);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_GE(r.excluded_points.size(), 5u);
  EXPECT_LE(r.rms_px, 1.5 * 0.3 * std::sqrt(2.0));
  for (const auto& id : r.excluded_points) EXPECT_TRUE(r.plane_points.count(id)) << id;
  EXPECT_LE(ProjectiveError(s, r), 0.05);
}

TEST(RefPlaneNormalisation, BasisChangeAndParallaxScalesKeepExactRecovery) {
  const Scene s = Random(20, 6, 12);
  for (int mask = 1; mask < 4; ++mask) {
    RefPlaneOptions o;
    o.use_basis_normalization = mask & 1;
    o.use_parallax_scales = mask & 2;
    o.weighting = Weighting::kUnitRays;
    const RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LE(ProjectiveError(s, r), 1e-9) << mask;
  }
}

TEST(SparseNullSpace, SymbolicAnalysisIsCachedWhileThePatternIsUnchanged) {
  RandomSceneOptions so;
  so.num_points = 40;
  so.num_views = 10;
  so.visibility = Visibility::kBand;
  so.noise_px = 0.3;
  RefPlaneOptions o;
  o.path = SolverPath::kSparse;
  o.near_plane = NearPlaneMode::kNone;
  o.reweight_max_iterations = 3;
  o.reweight_tolerance = 0;
  RefPlaneSolver solver(o);
  so.seed = 13;
  const Scene a = RandomScene(so);
  so.seed = 14;
  const Scene b = RandomScene(so);  // same visibility pattern, other geometry and noise
  ASSERT_TRUE(solver.Solve(a.views, a.reference).ok());
  const RefPlaneResult rb = solver.Solve(b.views, b.reference);
  ASSERT_TRUE(rb.ok());
  EXPECT_LE(rb.rms_px, 1.5 * std::sqrt(2.0) * 0.3);
  // Direct check on the internal solver: same pattern = one analysis, changed pattern = another.
  internal::SparseNullSpaceSolver sp;
  internal::NullSpaceProblem p;
  p.num_points = 3;
  p.num_views = 2;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) p.blocks.push_back({i, j, Eigen::Matrix<double, 2, 3>::Random()});
  EXPECT_TRUE(sp.Solve(p, 50, 1e-14).ok);
  for (auto& blk : p.blocks) blk.A = Eigen::Matrix<double, 2, 3>::Random();
  EXPECT_TRUE(sp.Solve(p, 50, 1e-14).ok);
  EXPECT_EQ(sp.symbolic_analyses(), 1);
  p.blocks.pop_back();
  EXPECT_TRUE(sp.Solve(p, 50, 1e-14).ok);
  EXPECT_EQ(sp.symbolic_analyses(), 2);
}

}  // namespace
}  // namespace rigrecon::refplane
