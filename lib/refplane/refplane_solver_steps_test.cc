// Each step of the reference-plane solver alone (refplane_solver_steps.h), on small synthetic scenes with known
// geometry: what it computes and the status it returns when its input is degenerate.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "refplane/refplane_scene.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_solver_steps.h"

namespace rigrecon::refplane {
namespace {

Scene SmallScene(uint64_t seed = 3, bool calibrated = false, double noise_px = 0, int num_points = 10,
                 int num_views = 4) {
  RandomSceneOptions so;
  so.seed = seed;
  so.num_points = num_points;
  so.num_views = num_views;
  so.with_calibration = calibrated;
  so.noise_px = noise_px;
  return RandomScene(so);
}

TEST(RefPlaneSteps, PrepareViewsComputesTheBasisHomographyAndDropsViewsWithoutTheReference) {
  Scene s = SmallScene();
  s.views[2].points.erase(s.reference[1]);
  const PreparedViews p = PrepareViews(s.views, s.reference, RefPlaneOptions{});
  ASSERT_TRUE(p.ok()) << p.message;
  ASSERT_EQ(p.views.size(), 3u);
  EXPECT_EQ(p.dropped_views, std::vector<int>{2});
  // Eq 23: H e_i ~ x_i and H (1,1,1) ~ x_4.
  const PreparedView& v = p.views[0];
  const Eigen::Vector3d basis[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                    Eigen::Vector3d::Ones()};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d y = v.H * basis[k];
    EXPECT_LT((y.head<2>() / y[2] - s.views[0].points.at(s.reference[k])).norm(), 1e-9) << k;
  }
  EXPECT_LT((v.H * v.Hinv - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  // Projective mode: the reference points do not enter S.
  for (const auto& [id, x] : p.points[0]) EXPECT_NE(id.rfind("ref:", 0), 0u) << id;

  RefPlaneOptions fail;
  fail.missing_reference = MissingReferencePolicy::kFail;
  EXPECT_EQ(PrepareViews(s.views, s.reference, fail).status, Status::kMissingReference);
  EXPECT_EQ(PrepareViews(s.views, {"ref:0", "ref:0", "ref:2", "ref:3"}, {}).status, Status::kMissingReference);
  // Three reference points collinear in a view.
  Scene c = SmallScene();
  c.views[0].points[c.reference[2]] =
      0.5 * (c.views[0].points.at(c.reference[0]) + c.views[0].points.at(c.reference[1]));
  EXPECT_EQ(PrepareViews(c.views, c.reference, {}).status, Status::kDegenerateReference);
  // Fewer than two views left.
  const std::vector<View> one(s.views.begin(), s.views.begin() + 1);
  EXPECT_EQ(PrepareViews(one, s.reference, {}).status, Status::kTooFewViews);
}

TEST(RefPlaneSteps, PrepareViewsMetricUsesKRAndKeepsTheReferencePoints) {
  Scene s = SmallScene(4, /*calibrated=*/true);
  s.views[1].R_camera_world.reset();
  RefPlaneOptions o;
  o.metric = true;
  const PreparedViews p = PrepareViews(s.views, s.reference, o);
  ASSERT_TRUE(p.ok()) << p.message;
  EXPECT_EQ(p.dropped_views, std::vector<int>{1});
  EXPECT_LT((p.views[0].H - s.cameras[0].K * s.cameras[0].R_camera_world).norm(), 1e-12);
  EXPECT_EQ(p.points[0].size(), s.views[0].points.size());  // reference points included
}

TEST(RefPlaneSteps, BuildProblemPrunesUnderconstrainedPointsAndViewsAndMakesUnitRays) {
  Scene s = SmallScene(5);
  s.views[0].points["lonely"] = Eigen::Vector2d(100, 100);  // seen once
  // View 3 keeps one non-reference point: after pruning it has < 2 points.
  std::map<std::string, Eigen::Vector2d> kept;
  for (const auto& id : s.reference) kept[id] = s.views[3].points.at(id);
  kept["p:0"] = s.views[3].points.at("p:0");
  s.views[3].points = kept;
  const PreparedViews p = PrepareViews(s.views, s.reference, {});
  ASSERT_TRUE(p.ok());
  const BuiltProblem b = BuildProblem(p, {});
  ASSERT_TRUE(b.ok()) << b.message;
  EXPECT_EQ(b.dropped_views, std::vector<int>{3});
  EXPECT_EQ(b.dropped_points, std::vector<std::string>{"lonely"});
  EXPECT_EQ(b.problem.views.size(), 3u);
  EXPECT_EQ(b.problem.point_ids.size(), 10u);
  int obs = 0;
  for (const PreparedView& v : b.problem.views) {
    for (const Obs& o : v.obs) {
      EXPECT_NEAR(o.ray.norm(), 1.0, 1e-12);
      const Eigen::Vector3d y = v.H * o.ray;  // p' maps back to the pixel
      EXPECT_LT((y.head<2>() / y[2] - o.px).norm(), 1e-9);
      ++obs;
    }
  }
  EXPECT_EQ(b.num_observations, obs);
  for (size_t i = 0; i < b.problem.point_obs.size(); ++i) EXPECT_GE(b.problem.point_obs[i].size(), 2u);

  RefPlaneOptions keep;
  keep.prune_underconstrained = false;
  EXPECT_EQ(BuildProblem(p, keep).problem.point_ids.size(), 11u);
  // One non-reference point left: too few (Thm 2 needs 2).
  Scene t = SmallScene(6);
  for (View& v : t.views)
    for (auto it = v.points.begin(); it != v.points.end();)
      it = (it->first.rfind("ref:", 0) == 0 || it->first == "p:0") ? std::next(it) : v.points.erase(it);
  EXPECT_EQ(BuildProblem(PrepareViews(t.views, t.reference, {}), {}).status, Status::kTooFewPoints);
}

TEST(RefPlaneSteps, ParallaxIsZeroOnThePlaneAndGrowsWithTheHeight) {
  std::map<std::string, Eigen::Vector3d> pts = {{"p:on", {0.5, -0.5, 0.0}}, {"p:low", {0.5, 0.5, 0.2}},
                                               {"p:high", {-0.5, 0.5, 2.0}}};
  const Scene s = SceneFromGeometry(pts, {{10, 2, 6}, {-8, 6, 7}, {3, -11, 5}}, Eigen::Vector3d(0, 0, 1));
  const PreparedViews p = PrepareViews(s.views, s.reference, {});
  const BuiltProblem b = BuildProblem(p, {});
  ASSERT_TRUE(b.ok()) << b.message;
  std::map<std::string, double> par;
  const std::vector<double> v = Parallax(b.problem, 30, /*metric=*/false);
  for (size_t i = 0; i < v.size(); ++i) par[b.problem.point_ids[i]] = v[i];
  EXPECT_LT(par.at("p:on"), 1e-9);
  EXPECT_GT(par.at("p:low"), 1.0);
  EXPECT_GT(par.at("p:high"), par.at("p:low"));
  // Metric (plane at infinity): every finite point has parallax, also for views > 90 deg apart; bounded by
  // f * pi.
  Scene m = s;
  for (size_t j = 0; j < m.views.size(); ++j) m.views[j].K = m.cameras[j].K, m.views[j].R_camera_world = m.cameras[j].R_camera_world;
  RefPlaneOptions mo;
  mo.metric = true;
  const BuiltProblem bm = BuildProblem(PrepareViews(m.views, m.reference, mo), mo);
  for (double x : Parallax(bm.problem, 30, /*metric=*/true)) {
    EXPECT_GT(x, 10.0);
    EXPECT_LT(x, 1000 * M_PI);
  }
}

TEST(RefPlaneSteps, MetricGaugePutsTheReferenceOnItsDeclaredPoints) {
  // An estimate that is the world scaled by 0.5 and shifted: the gauge undoes it.
  Estimate e;
  const std::array<Eigen::Vector3d, 4> w = {Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(2, -1, 0),
                                            Eigen::Vector3d(2, 1, 0), Eigen::Vector3d(-1, 1, 0)};
  const Eigen::Vector3d shift(3, -2, 7);
  for (const auto& x : w) e.X.push_back((Eigen::Vector4d() << 0.5 * x + shift, 1.0).finished());
  e.X.push_back((Eigen::Vector4d() << 0.5 * Eigen::Vector3d(0.3, 0.2, 1.5) + shift, 1.0).finished());
  e.Q.push_back(0.5 * Eigen::Vector3d(4, 5, 6) + shift);
  e.used.assign(5, true);
  RefPlaneOptions o;
  o.metric = true;
  o.reference_world = w;
  const MetricGauge g = MetricGaugeFrom(e, {0, 1, 2, 3}, o);
  EXPECT_EQ(g.kind, MetricGauge::Kind::kReferenceWorld);
  EXPECT_NEAR(g.scale, 2.0, 1e-12);
  Estimate a = e;
  ApplyMetricGauge(g, &a);
  for (int k = 0; k < 4; ++k) EXPECT_LT((a.X[k].head<3>() - w[k]).norm(), 1e-12);
  EXPECT_LT((a.X[4].head<3>() - Eigen::Vector3d(0.3, 0.2, 1.5)).norm(), 1e-12);
  EXPECT_LT((a.Q[0] - Eigen::Vector3d(4, 5, 6)).norm(), 1e-12);
  // Without a declared geometry: centroid at the origin and mean side metric_reference_side.
  o.reference_world.reset();
  o.metric_reference_side = 2.0;
  const MetricGauge gs = MetricGaugeFrom(e, {0, 1, 2, 3}, o);
  EXPECT_EQ(gs.kind, MetricGauge::Kind::kReferenceSide);
  EXPECT_NEAR(gs.scale, 2.0 / (0.5 * 2.5), 1e-12);  // sides 3, 2, 3, 2 scaled by 0.5: mean 1.25
  // Not all four reference points: the points' RMS radius 1.
  EXPECT_EQ(MetricGaugeFrom(e, {0, 1, 2}, o).kind, MetricGauge::Kind::kPointSpread);
}

TEST(RefPlaneSteps, PredictErrorScalesWithSigmaAndJudgeStatusComparesItWithTheLimit) {
  const Scene s = SmallScene(7, /*calibrated=*/false, /*noise_px=*/1.0, 12, 5);
  // The estimate: a full solve's points and centres (same canonical frame and view order as the problem).
  const BuiltProblem b = BuildProblem(PrepareViews(s.views, s.reference, {}), {});
  ASSERT_TRUE(b.ok());
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.views.size(), b.problem.views.size());
  Estimate e;
  for (const std::string& id : b.problem.point_ids) {
    const bool finite = r.points.count(id) > 0;
    e.used.push_back(finite);
    e.X.push_back((Eigen::Vector4d() << (finite ? r.points.at(id) : r.plane_points.at(id)), finite ? 1.0 : 0.0).finished());
  }
  for (const ViewResult& v : r.views) e.Q.push_back(v.center);
  // The prediction is sigma * sqrt(sum 1 / s_k^2) (B.11.1).
  const std::vector<double> sv = {2.0, 4.0};
  RefPlaneOptions o;
  o.pixel_sigma = 0.5;
  const PredictedError p = PredictError(b.problem, e, sv, o);
  EXPECT_TRUE(p.sigma_configured);
  EXPECT_NEAR(p.predicted_error, 0.5 * std::sqrt(1 / 4.0 + 1 / 16.0), 1e-12);
  o.pixel_sigma = 0;  // from the residual: close to the 1 px of the scene
  const PredictedError q = PredictError(b.problem, e, sv, o);
  EXPECT_FALSE(q.sigma_configured);
  EXPECT_GT(q.sigma_px, 0.6);
  EXPECT_LT(q.sigma_px, 1.5);
  EXPECT_TRUE(std::isinf(PredictError(b.problem, e, {}, o).predicted_error));

  const std::vector<double> par = Parallax(b.problem, 30, false);
  StatusInputs in;
  in.problem = &b.problem;
  in.views = &s.views;
  in.estimate = &e;
  in.parallax = &par;
  in.rms_px = 1.0;
  in.prediction = &p;
  RefPlaneOptions lim;
  lim.max_predicted_error = 2 * p.predicted_error;
  EXPECT_EQ(JudgeStatus(in, lim).status, Status::kOk);
  lim.max_predicted_error = 0.5 * p.predicted_error;
  const RefPlaneStepStatus ill = JudgeStatus(in, lim);
  EXPECT_EQ(ill.status, Status::kIllConditioned);
  EXPECT_NE(ill.message.find("B.11"), std::string::npos) << ill.message;
  in.null_space_dimension = 5;
  EXPECT_EQ(JudgeStatus(in, lim).status, Status::kCriticalConfiguration);
  in.null_space_dimension = 4;
  in.rms_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(JudgeStatus(in, {}).status, Status::kNumericalFailure);
}

}  // namespace
}  // namespace rigrecon::refplane
