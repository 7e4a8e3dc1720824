// Refinement against the maximum-likelihood value (a refinement started from the ground truth), for widely spread
// and smooth motion (MATH C.1), and linear growth of the errors with the pixel noise.
#include "planar/planar_refinement.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "planar/planar_alignment.h"
#include "planar/planar_scene.h"
#include "planar/planar_refinement_cost.h"

namespace rigrecon::planar {
namespace {

struct SceneRun {
  double closed_rms = 0, refined_rms = 0, ml_rms = 0;
  PlanarErrors closed_err, refined_err;
  bool closed_ok = false;
};

SceneRun RunScene(SceneMotion motion, double sigma, uint32_t seed) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 10;
  o.num_frames = 60;
  o.motion = motion;
  o.noise_sigma_px = sigma;
  o.seed = seed;
  const PlanarScene scene = MakePlanarScene(o);
  SceneRun run;
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  run.closed_ok = SolvePlanarMotion(scene.problem, {}, &sol, &sum);
  EXPECT_TRUE(sum.has_solution) << sum.message;
  run.closed_rms = sum.rms_px;
  run.closed_err = EvaluatePlanarSolution(sol, scene.truth);
  PlanarRefineSummary rs;
  EXPECT_TRUE(RefinePlanarMotion(scene.problem, {}, &sol, &rs)) << rs.message;
  EXPECT_NEAR(rs.initial_rms_px, sum.rms_px, 1e-9);
  run.refined_rms = rs.final_rms_px;
  run.refined_err = EvaluatePlanarSolution(sol, scene.truth);
  PlanarMotionSolution ml = scene.truth;
  EXPECT_TRUE(RefinePlanarMotion(scene.problem, {}, &ml, &rs)) << rs.message;
  run.ml_rms = rs.final_rms_px;
  return run;
}

TEST(PlanarRefine, NoiseFreeStaysExact) {
  const SceneRun r = RunScene(SceneMotion::kSpread, 0.0, 1);
  EXPECT_LE(r.refined_rms, 1e-8);
  EXPECT_LE(r.refined_err.angle_max_rad, 1e-8);
}

TEST(PlanarRefine, ReachesTheMaximumLikelihoodValue) {
  for (auto motion : {SceneMotion::kSpread, SceneMotion::kSmooth})
    for (double sigma : {0.5, 1.0})
      for (uint32_t seed : {1u, 2u, 3u}) {
        const SceneRun r = RunScene(motion, sigma, seed);
        const std::string what = "motion " + std::to_string(static_cast<int>(motion)) + " sigma " +
                                 std::to_string(sigma) + " seed " + std::to_string(seed);
        EXPECT_LE(r.refined_rms, 1.02 * r.ml_rms) << what << " closed " << r.closed_rms;
        // The ML residual of 2-D points is about sqrt(2) sigma.
        EXPECT_NEAR(r.ml_rms, std::sqrt(2.0) * sigma, 0.15 * sigma) << what;
        if (motion == SceneMotion::kSpread) {
          EXPECT_TRUE(r.closed_ok) << what;
          EXPECT_LE(r.closed_rms, 1.2 * r.ml_rms) << what;
        }
      }
}

TEST(PlanarRefine, ErrorsGrowLinearlyWithNoise) {
  for (auto motion : {SceneMotion::kSpread, SceneMotion::kSmooth}) {
    double ang[3] = {0, 0, 0}, pts[3] = {0, 0, 0};
    const double sigmas[3] = {0.25, 0.5, 1.0};
    for (int i = 0; i < 3; ++i)
      for (uint32_t seed = 1; seed <= 4; ++seed) {
        const SceneRun r = RunScene(motion, sigmas[i], seed);
        ang[i] += r.refined_err.angle_rms_rad / 4;
        pts[i] += r.refined_err.points_rel / 4;
      }
    for (int i = 0; i < 2; ++i) {
      // Doubling sigma doubles the errors (first-order statistics), within the spread of 4 seeds.
      EXPECT_NEAR(ang[i + 1] / ang[i], 2.0, 0.5) << static_cast<int>(motion) << " " << i;
      EXPECT_NEAR(pts[i + 1] / pts[i], 2.0, 0.5) << static_cast<int>(motion) << " " << i;
    }
    EXPECT_GT(ang[0], 0.0);
  }
}

// The analytic Jacobians of the refinement's residual against automatic differentiation of the same formula, at
// random points, both with the camera's precomputed rotation and without it (perturbed omega).
TEST(PlanarRefineCost, AnalyticJacobiansMatchAutomaticDifferentiation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    double pose[3] = {U(rng) * 2, U(rng), U(rng)}, omega[3] = {U(rng), U(rng), U(rng)}, sb[3] = {U(rng), 100 * U(rng), 100 * U(rng)},
           s[3] = {U(rng), U(rng), U(rng)};
    const double u = 50 * U(rng), v = 50 * U(rng);
    internal::CameraRotation rot;
    rot.Update(omega);
    const double* params[4] = {pose, omega, sb, s};
    ceres::AutoDiffCostFunction<internal::AffineReprojection, 2, 3, 3, 3, 3> ad(new internal::AffineReprojection(u, v));
    const internal::CameraRotation* caches[2] = {&rot, nullptr};
    for (const internal::CameraRotation* cache : caches) {
      internal::AnalyticAffineReprojection an(u, v, cache);
      double ra[2], rb[2], Ja[4][6], Jb[4][6];
      double* ja[4] = {Ja[0], Ja[1], Ja[2], Ja[3]};
      double* jb[4] = {Jb[0], Jb[1], Jb[2], Jb[3]};
      ASSERT_TRUE(ad.Evaluate(params, ra, ja));
      ASSERT_TRUE(an.Evaluate(params, rb, jb));
      for (int i = 0; i < 2; ++i) EXPECT_NEAR(ra[i], rb[i], 1e-9 * (1 + std::abs(ra[i])));
      for (int b = 0; b < 4; ++b) {
        for (int i = 0; i < 6; ++i) EXPECT_NEAR(Ja[b][i], Jb[b][i], 1e-9 * (1 + std::abs(Ja[b][i]))) << "block " << b << " entry " << i;
      }
    }
  }
}

}  // namespace
}  // namespace rigrecon::planar
