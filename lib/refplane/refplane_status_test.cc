// The noise-aware status (docs/math.md §B.11) and the refinement that runs whenever the linear result is finite
// and complete (refplane_refinement.h): the status follows the accuracy in both directions, the refined result
// reports its status before and after and why it changed. Fixed seeds.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_result_io.h"
#include "refplane/refplane_scene.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {
namespace {

Scene Paper(PaperSequence seq, double sigma, uint64_t seed) {
  PaperSceneOptions o;
  o.sequence = seq;
  o.noise_px = sigma;
  o.seed = seed;
  return PaperCubeScene(o);
}

// RMS 3-D error of points and centres after the projective alignment of §B.9, relative to the truth's spread.
double Error3d(const Scene& s, const RefPlaneResult& r) {
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> tp, ec, tc;
  for (const auto& [id, x] : r.points) ep.push_back(x.homogeneous()), tp.push_back(s.points.at(id));
  for (const auto& [id, x] : r.plane_points) ep.push_back((Eigen::Vector4d() << x, 0.0).finished()), tp.push_back(s.points.at(id));
  for (const ViewResult& v : r.views) ec.push_back(v.center), tc.push_back(s.cameras[v.input_index].center_world);
  const AlignmentError e = AlignProjective(ep, tp, ec, tc);
  EXPECT_TRUE(e.ok);
  return std::hypot(e.points_rel * std::sqrt(e.num_points), e.centers_rel * std::sqrt(e.num_centers)) /
         std::sqrt(e.num_points + e.num_centers);
}

TEST(RefPlaneStatus, PaperTranslationAtOnePixelIsOk) {
  // The paper's forward-motion sequence: the legacy gate (sigma5/sigma4 < 3) flagged it; its error is ordinary.
  for (uint64_t seed : {11, 12, 13, 14}) {
    const Scene s = Paper(PaperSequence::kTranslation, 1.0, seed);
    const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
    EXPECT_TRUE(r.ok()) << r.message;
    EXPECT_GT(r.predicted_error, 0);
    EXPECT_LT(r.predicted_error, r.max_predicted_error);
    EXPECT_FALSE(r.sigma_configured);
    // The residual's sigma estimate is near the true 1 px (the basis noise adds a little).
    EXPECT_GT(r.sigma_px, 0.8);
    EXPECT_LT(r.sigma_px, 1.6);
  }
}

TEST(RefPlaneStatus, PredictedErrorTracksTheActualError) {
  // First order (B.11.1) against the measured 3-D error, CIR and TRA at 0.5 and 2 px. With a perfect basis (no
  // noise on the 4 reference points: the model of B.11.1) the same order of magnitude; with noise on the
  // reference points too, the basis error adds to it (B.11 "sigma"), so the prediction is low but not by orders.
  for (bool perfect : {true, false}) {
    for (PaperSequence seq : {PaperSequence::kCircle, PaperSequence::kTranslation}) {
      for (double sigma : {0.5, 2.0}) {
        double sum_log = 0;
        const int trials = 4;
        for (int t = 0; t < trials; ++t) {
          PaperSceneOptions po;
          po.sequence = seq;
          po.noise_px = sigma;
          po.perfect_basis = perfect;
          po.seed = 40 + t;
          const Scene s = PaperCubeScene(po);
          const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
          ASSERT_FALSE(r.views.empty()) << r.message;
          sum_log += std::log(Error3d(s, r) / r.predicted_error);
        }
        const double ratio = std::exp(sum_log / trials);  // geometric mean of actual / predicted
        SCOPED_TRACE(testing::Message() << "perfect basis " << perfect << " sequence " << static_cast<int>(seq)
                                        << " sigma " << sigma << " actual / predicted " << ratio);
        EXPECT_GT(ratio, 0.25);
        EXPECT_LT(ratio, perfect ? 4.0 : 10.0);
      }
    }
  }
}

TEST(RefPlaneStatus, ConfiguredSigmaIsUsed) {
  const Scene s = Paper(PaperSequence::kCircle, 1.0, 5);
  const RefPlaneResult est = SolveRefPlane(s.views, s.reference);
  RefPlaneOptions o;
  o.pixel_sigma = 2 * est.sigma_px;
  const RefPlaneResult conf = SolveRefPlane(s.views, s.reference, o);
  EXPECT_TRUE(conf.sigma_configured);
  EXPECT_DOUBLE_EQ(conf.sigma_px, o.pixel_sigma);
  EXPECT_NEAR(conf.predicted_error, 2 * est.predicted_error, 1e-9 * est.predicted_error);
}

TEST(RefPlaneStatus, NearCriticalIsIllConditionedAndPoor) {
  // Centres close to a line through one point (Thm 3 b, B.10) with 1 px noise: predicted and actual errors large.
  Scene base = Paper(PaperSequence::kCircle, 0, 1);
  std::map<std::string, Eigen::Vector3d> pts;
  for (const auto& [id, x] : base.points)
    if (id.rfind("cube:", 0) == 0) pts[id] = x;
  const Eigen::Vector3d p0 = pts.begin()->second, dir = Eigen::Vector3d(0.6, -0.5, 0.62).normalized();
  std::vector<Eigen::Vector3d> centers;
  int k = 0;
  for (double t : {8.0, 10.0, 12.5, 15.0, 18.0}) centers.push_back(p0 + t * dir + 0.02 * Eigen::Vector3d(k % 2, (k + 1) % 2, 0)), ++k;
  int ill = 0;
  for (uint64_t seed : {3, 4, 5, 6}) {
    const Scene s = SceneFromGeometry(pts, centers, Eigen::Vector3d(0, 0, 1), {}, 1.0, seed);
    RefPlaneOptions o;
    o.near_plane = NearPlaneMode::kNone;
    const RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
    ill += r.status == Status::kIllConditioned;
    if (r.status == Status::kIllConditioned) {
      EXPECT_GT(Error3d(s, r), 0.05) << "ILL_CONDITIONED but accurate";
    }
  }
  EXPECT_EQ(ill, 4);
}

TEST(RefPlaneRefine, RunsWhateverTheLinearStatusAndReportsTheChange) {
  const Scene s = Paper(PaperSequence::kTranslation, 1.0, 21);
  RefPlaneResult probe = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(probe.ok()) << probe.message;
  const double before = probe.predicted_error;
  const RefineSummary ps = RefineRefPlane(s.views, &probe);
  ASSERT_TRUE(ps.ok) << ps.message;
  const double after = probe.predicted_error;
  ASSERT_LT(after, before);  // the refined residual is lower: the estimated sigma drops
  // A limit between the two: the linear result is ILL_CONDITIONED, the refined one OK.
  RefPlaneOptions o;
  o.max_predicted_error = std::sqrt(before * after);
  RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
  EXPECT_EQ(r.status, Status::kIllConditioned) << r.message;
  const RefineSummary sum = RefineRefPlane(s.views, &r);
  EXPECT_TRUE(sum.ok) << sum.message;
  EXPECT_EQ(sum.outcome, RefineOutcome::kConverged);
  EXPECT_EQ(sum.status_before, Status::kIllConditioned);
  EXPECT_EQ(sum.status_after, Status::kOk);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_TRUE(r.refined);
  EXPECT_EQ(r.linear_status, Status::kIllConditioned);
  EXPECT_EQ(r.refine_outcome, RefineOutcome::kConverged);
  EXPECT_NE(r.status_change.find("ILL_CONDITIONED -> OK"), std::string::npos) << r.status_change;
  EXPECT_LT(r.rms_px, r.rms_px_before_refine);
  // The JSON carries it all.
  const RefPlaneResult back = ParseRefPlaneResult(RefPlaneResultToJson(r));
  EXPECT_EQ(back.linear_status, Status::kIllConditioned);
  EXPECT_EQ(back.refine_outcome, RefineOutcome::kConverged);
  EXPECT_EQ(back.status_change, r.status_change);
  EXPECT_DOUBLE_EQ(back.predicted_error, r.predicted_error);
}

TEST(RefPlaneRefine, ConfiguredSigmaKeepsAGeometricIllConditioning) {
  const Scene s = Paper(PaperSequence::kTranslation, 1.0, 22);
  RefPlaneOptions o;
  o.pixel_sigma = 1.0;
  o.max_predicted_error = 1e-5;  // far below what 1 px can give here
  RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
  ASSERT_EQ(r.status, Status::kIllConditioned);
  const RefineSummary sum = RefineRefPlane(s.views, &r);
  EXPECT_TRUE(sum.ok);
  EXPECT_EQ(r.status, Status::kIllConditioned) << "the geometry did not change";
  EXPECT_TRUE(r.status_change.empty()) << r.status_change;
  EXPECT_DOUBLE_EQ(r.predicted_error, r.predicted_error_linear);
}

TEST(RefPlaneRefine, NotConvergedIsReported) {
  const Scene s = Paper(PaperSequence::kCircle, 2.0, 23);
  RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  RefineOptions ro;
  ro.max_iterations = 1;
  const RefineSummary sum = RefineRefPlane(s.views, &r, ro);
  EXPECT_EQ(sum.outcome, RefineOutcome::kNotConverged);
  EXPECT_EQ(r.status, Status::kNotConverged);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.refined);
  EXPECT_NE(r.status_change.find("did not converge"), std::string::npos) << r.status_change;
}

TEST(RefPlaneRefine, NothingToRefineWithoutAnEstimate) {
  Scene s = Paper(PaperSequence::kCircle, 1.0, 24);
  s.views.resize(1);
  RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_EQ(r.status, Status::kTooFewViews);
  EXPECT_FALSE(IsRefinable(r));
  const RefineSummary sum = RefineRefPlane(s.views, &r);
  EXPECT_FALSE(sum.ok);
  EXPECT_EQ(sum.outcome, RefineOutcome::kNotRefinable);
  EXPECT_EQ(r.status, Status::kTooFewViews);
  EXPECT_FALSE(r.refined);
}

}  // namespace
}  // namespace rigrecon::refplane
