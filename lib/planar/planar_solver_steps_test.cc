// Each step of the closed form (planar_solver_steps.h) alone on noise-free scenes, against what docs/math.md §A
// says it must produce: normalisation, the rank-5 factorization, the motion rank, the trigonometric transform
// (the angles up to the gauge alpha_1 = 0 and the sense of rotation), the per-camera planar rows, the metric
// upgrade (camera scales up to one global scale) and the final linear step (exact reprojection).
#include "planar/planar_solver_steps.h"

#include <cmath>

#include <Eigen/LU>  // determinant()
#include <gtest/gtest.h>

#include "planar/planar_scene.h"

namespace rigrecon::planar {
namespace {

PlanarScene Scene(SceneMotion motion = SceneMotion::kSpread, uint32_t seed = 4) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 6;
  o.num_frames = 40;
  o.motion = motion;
  o.seed = seed;
  return MakePlanarScene(o);
}

TEST(PlanarSteps, NormalizeCentresEveryCameraAndScalesToUnitRms) {
  const PlanarScene scene = Scene();
  const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
  ASSERT_TRUE(d.ok()) << d.message;
  EXPECT_EQ(d.num_points, 18);
  EXPECT_EQ(d.W.rows(), 40);
  EXPECT_EQ(d.W.cols(), 36);
  EXPECT_NEAR(std::sqrt(d.W.squaredNorm() / static_cast<double>(d.W.size())), 1.0, 1e-12);
  for (const PlanarCameraColumns& c : d.cameras)
    for (int r = 0; r < 2; ++r) {
      double sum = 0.0;
      for (int n = 0; n < c.num_points; ++n) sum += d.W.col(c.first_column + 2 * n + r).sum();
      EXPECT_NEAR(sum, 0.0, 1e-9);
    }
  // Undoing the normalisation gives the pixels back.
  const PlanarCameraColumns& c1 = d.cameras[1];
  EXPECT_NEAR(d.W(7, c1.first_column + 3) / d.scale + c1.centroid[1], scene.problem.cameras[1].W(7, 3), 1e-9);

  PlanarMotionProblem few = scene.problem;
  few.utimes.resize(13);
  for (auto& c : few.cameras) c.W.conservativeResize(13, Eigen::NoChange);
  EXPECT_EQ(NormalizeMeasurements(few).status, PlanarMotionStatus::kTooFewFrames);
  PlanarMotionProblem bad = scene.problem;
  bad.cameras[2].W(3, 3) = std::nan("");
  EXPECT_EQ(NormalizeMeasurements(bad).status, PlanarMotionStatus::kInvalidInput);
  bad.cameras.clear();
  EXPECT_EQ(NormalizeMeasurements(bad).status, PlanarMotionStatus::kInvalidInput);
}

TEST(PlanarSteps, FactorizationIsExactAtRank5AndBothMethodsAgree) {
  const PlanarScene scene = Scene();
  const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
  PlanarMotionOptions iterate, svd;
  svd.factorization = PlanarFactorization::kFullSvd;
  const Rank5Factorization a = FactorizeRank5(d.W, iterate), b = FactorizeRank5(d.W, svd);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(a.iterations, 0);
  EXPECT_EQ(b.iterations, 0);
  EXPECT_LT(a.residual2, 1e-20 * d.W.squaredNorm());  // noise-free W has rank 5 (docs/math.md §A.1)
  EXPECT_LT((a.Mh.transpose() * a.Mh - Eigen::MatrixXd::Identity(5, 5)).norm(), 1e-12);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(a.singular_values[i], b.singular_values[i], 1e-9 * b.singular_values[0]);
  // The same subspace: the projector onto span(Mh).
  EXPECT_LT((a.Mh * a.Mh.transpose() - b.Mh * b.Mh.transpose()).norm(), 1e-9);
}

TEST(PlanarSteps, MotionRankNamesTheDegenerateMotions) {
  PlanarMotionOptions options;
  const struct {
    SceneMotion motion;
    int rank;
    PlanarMotionStatus status;
  } cases[] = {{SceneMotion::kSpread, 5, PlanarMotionStatus::kOk},
               {SceneMotion::kStraightLine, 4, PlanarMotionStatus::kStraightLineTranslation},
               {SceneMotion::kFixedCentre, 3, PlanarMotionStatus::kRotationWithoutFreeTranslation},
               {SceneMotion::kPureTranslation, 3, PlanarMotionStatus::kNoRotation}};
  for (const auto& c : cases) {
    const PlanarScene scene = Scene(c.motion);
    const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
    const MotionRank m = JudgeMotionRank(d, FactorizeRank5(d.W, options), options);
    EXPECT_EQ(m.rank, c.rank) << static_cast<int>(c.motion);
    EXPECT_EQ(m.status, c.status) << m.message;
  }
}

TEST(PlanarSteps, TrigonometricTransformRecoversTheAnglesUpToTheGauge) {
  for (uint32_t seed : {4u, 9u}) {
    const PlanarScene scene = Scene(SceneMotion::kSpread, seed);
    PlanarMotionOptions options;
    const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
    const Rank5Factorization fac = FactorizeRank5(d.W, options);
    const TrigonometricTransform tr = SolveTrigonometricTransform(fac.Mh, fac.Ah, options);
    ASSERT_TRUE(tr.ok()) << tr.message;
    EXPECT_LT(tr.trig_ratio, 1e-6);  // a 1-D null space (spread angles)
    EXPECT_FALSE(tr.searched);
    // Mt = [c, 1 - c, s, m4, m5]: c^2 + s^2 = 1, the first two columns sum to 1 (Eq 9).
    const Eigen::Index F = tr.Mt.rows();
    for (Eigen::Index f = 0; f < F; ++f) {
      EXPECT_NEAR(tr.Mt(f, 0) * tr.Mt(f, 0) + tr.Mt(f, 2) * tr.Mt(f, 2), 1.0, 1e-9);
      EXPECT_NEAR(tr.Mt(f, 0) + tr.Mt(f, 1), 1.0, 1e-9);
    }
    // Angles: alpha_f - alpha_0 with one sign (the sense of rotation is a gauge, fixed by net rotation >= 0).
    const Eigen::VectorXd& truth = scene.truth.angle;
    int sign = 0;
    for (Eigen::Index f = 1; f < F && sign == 0; ++f) {
      const double est = std::atan2(tr.Mt(f, 2), tr.Mt(f, 0));
      const double dt = std::remainder(truth[f] - truth[0], 2 * M_PI);
      if (std::abs(dt) > 0.1) sign = est * dt > 0 ? 1 : -1;
    }
    ASSERT_NE(sign, 0);
    for (Eigen::Index f = 0; f < F; ++f) {
      const double est = std::atan2(tr.Mt(f, 2), tr.Mt(f, 0));
      EXPECT_NEAR(std::remainder(est - sign * (truth[f] - truth[0]), 2 * M_PI), 0.0, 1e-8) << f;
    }
    // At reproduces Ah through Q.
    EXPECT_LT((tr.Q * tr.At - fac.Ah).norm(), 1e-9 * fac.Ah.norm());
  }
}

TEST(PlanarSteps, TrigonometricTransformRefusesFewDistinctAngles) {
  const PlanarScene scene = Scene(SceneMotion::kFewAngles);
  PlanarMotionOptions options;
  const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
  const Rank5Factorization fac = FactorizeRank5(d.W, options);
  const TrigonometricTransform tr = SolveTrigonometricTransform(fac.Mh, fac.Ah, options);
  EXPECT_EQ(tr.status, PlanarMotionStatus::kTrigIllConditioned) << tr.message;
}

TEST(PlanarSteps, CameraStepsGiveTheTrueCameraScalesUpToOneGlobalScale) {
  const PlanarScene scene = Scene();
  PlanarMotionOptions options;
  const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
  const Rank5Factorization fac = FactorizeRank5(d.W, options);
  const TrigonometricTransform tr = SolveTrigonometricTransform(fac.Mh, fac.Ah, options);
  const PlanarCameras in_plane = ReconstructCamerasInPlane(tr.At, d.cameras, scene.problem, options);
  ASSERT_TRUE(in_plane.ok()) << in_plane.message;
  for (const CameraInPlane& c : in_plane.cameras) {
    EXPECT_TRUE(c.has_T);
    EXPECT_GT(c.pt_conditioning, 1e-2);
    // Pi^(k), the camera's planar rows in its own frame (Eq 19), is invertible for a camera off the plane.
    EXPECT_GT(std::abs(c.Pi_own.determinant()), 1e-12);
  }
  const CameraRegistration reg = RegisterCameras(in_plane.cameras);
  ASSERT_TRUE(reg.ok()) << reg.message;
  const MetricUpgrade metric = UpgradeToMetric(reg, in_plane.cameras, options);
  ASSERT_TRUE(metric.ok()) << metric.message;
  double mean = 0.0;
  for (const MetricCamera& c : metric.cameras) mean += c.rho / 3.0;
  EXPECT_NEAR(mean, 1.0, 1e-12);  // gauge: mean rho = 1 (normalised units)
  // rho_k / rho_l as in the truth (scaled-orthographic: rho = norm of a row of P[:, :3]).
  const double truth0 = scene.truth.cameras[0].P.row(0).head<3>().norm();
  for (int k = 1; k < 3; ++k) {
    const double truth_k = scene.truth.cameras[static_cast<std::size_t>(k)].P.row(0).head<3>().norm();
    EXPECT_NEAR(metric.cameras[static_cast<std::size_t>(k)].rho / metric.cameras[0].rho, truth_k / truth0, 1e-8);
  }
  // Metric: [Pi^T | w] has orthogonal rows of norm rho (A.7).
  for (const MetricCamera& c : metric.cameras) {
    Eigen::Matrix<double, 2, 3> C;
    C << c.Pi.transpose(), c.w;
    EXPECT_LT((C * C.transpose() - c.rho * c.rho * Eigen::Matrix2d::Identity()).norm(), 1e-9);
    EXPECT_GT(c.w.dot(options.up_in_image), 0.0);  // the axis points up in the image
  }

  PlanarMotionSolution solution;
  const PlanarStepStatus last = SolveFinalLinearStep(scene.problem, d, tr, metric, &solution);
  ASSERT_TRUE(last.ok()) << last.message;
  EXPECT_LT(ReprojectionRms(scene.problem, solution), 1e-9);
  EXPECT_NEAR(solution.angle[0], 0.0, 1e-12);  // gauge alpha_1 = 0
  EXPECT_LT(solution.t.col(0).norm(), 1e-12);  // gauge t_1 = 0
}

TEST(PlanarSteps, AllCamerasInTheMotionPlaneIsNamed) {
  PlanarSceneOptions o;
  o.num_cameras = 2;
  o.num_points_per_camera = 6;
  o.elevation_deg = {0.0, 0.0};
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionOptions options;
  const NormalizedMeasurements d = NormalizeMeasurements(scene.problem);
  const Rank5Factorization fac = FactorizeRank5(d.W, options);
  const TrigonometricTransform tr = SolveTrigonometricTransform(fac.Mh, fac.Ah, options);
  ASSERT_TRUE(tr.ok()) << tr.message;
  EXPECT_EQ(ReconstructCamerasInPlane(tr.At, d.cameras, scene.problem, options).status,
            PlanarMotionStatus::kAllCamerasInMotionPlane);
}

}  // namespace
}  // namespace rigrecon::planar
