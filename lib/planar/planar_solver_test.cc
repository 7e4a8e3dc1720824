// Geometry tests of the closed-form planar-motion solver (docs/math.md §A): exact recovery up to the gauge of A.9 on
// randomised noise-free scenes, the paper's two minimal cases, invariances, and the scoring itself.
#include "planar/planar_solver.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "planar/planar_alignment.h"
#include "planar/planar_scene.h"

namespace rigrecon::planar {
namespace {

constexpr double kExact = 1e-9;

struct Solved {
  PlanarMotionSolution solution;
  PlanarMotionSummary summary;
};

Solved Solve(const PlanarMotionProblem& problem, const PlanarMotionOptions& options = {}) {
  Solved s;
  SolvePlanarMotion(problem, options, &s.solution, &s.summary);
  return s;
}

void ExpectExact(const PlanarErrors& e, const std::string& what) {
  ASSERT_TRUE(e.valid) << what << ": " << e.message;
  EXPECT_LE(e.angle_max_rad, kExact) << what;
  EXPECT_LE(e.t_rel, kExact) << what;
  EXPECT_LE(e.points_rel, kExact) << what;
  EXPECT_LE(e.camera_rel, kExact) << what;
  EXPECT_LE(e.camera_translation_rel, kExact) << what;
}

TEST(PlanarSolver, ExactRecoveryOnRandomisedScenes) {
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 60; ++trial) {
    PlanarSceneOptions o;
    o.num_cameras = 1 + static_cast<int>(rng() % 6);
    o.points_per_camera.clear();
    int total = 0;
    for (int k = 0; k < o.num_cameras; ++k) {
      o.points_per_camera.push_back(1 + static_cast<int>(rng() % 30));
      total += o.points_per_camera.back();
    }
    if (total < 2) o.points_per_camera[0] = 2;
    // Frames from the minimum (14) to 300, biased to small windows.
    o.num_frames = trial % 3 == 0 ? 14 + static_cast<int>(rng() % 10) : 14 + static_cast<int>(rng() % 287);
    o.motion = trial % 2 == 0 ? SceneMotion::kSpread : SceneMotion::kSmooth;
    o.seed = 100 + trial;
    const PlanarScene scene = MakePlanarScene(o);
    const Solved s = Solve(scene.problem);
    const std::string what = "trial " + std::to_string(trial) + " K=" + std::to_string(o.num_cameras) +
                             " F=" + std::to_string(o.num_frames) + " N0=" + std::to_string(o.points_per_camera[0]);
    ASSERT_TRUE(s.summary.ok()) << what << ": " << StatusName(s.summary.status) << " " << s.summary.message;
    EXPECT_LE(s.summary.rms_px, 1e-8) << what;
    EXPECT_EQ(s.summary.motion_rank, 5) << what;
    ExpectExact(EvaluatePlanarSolution(s.solution, scene.truth), what);
    // Output conventions: gauges fixed as documented.
    EXPECT_LE(std::abs(s.solution.angle[0]), 1e-12);
    EXPECT_LE(s.solution.t.col(0).norm(), 1e-12);
    double mean_rho = 0;
    for (const auto& c : s.solution.cameras) {
      mean_rho += c.rho / o.num_cameras;
      EXPECT_LE(std::abs(c.points.row(2).mean()), 1e-9) << what;  // equal-height convention
      EXPECT_GT(c.P.col(2).dot(Eigen::Vector2d(0, -1)), 0.0) << what;  // axis points up in the image
      const Eigen::Matrix2d PPt = c.P.leftCols<3>() * c.P.leftCols<3>().transpose();
      EXPECT_LE((PPt - c.rho * c.rho * Eigen::Matrix2d::Identity()).norm(), 1e-9 * c.rho * c.rho) << what;
    }
    EXPECT_NEAR(mean_rho, 1.0, 1e-12) << what;
  }
}

TEST(PlanarSolver, FullSvdAndSubspaceIterationAgree) {
  PlanarSceneOptions o;
  o.num_cameras = 4;
  o.num_points_per_camera = 20;
  o.num_frames = 60;
  o.noise_sigma_px = 0.5;
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionOptions full;
  full.factorization = PlanarFactorization::kFullSvd;
  const Solved a = Solve(scene.problem), b = Solve(scene.problem, full);
  ASSERT_TRUE(a.summary.ok() && b.summary.ok());
  EXPECT_NEAR(a.summary.rms_px, b.summary.rms_px, 1e-9);
  for (int i = 0; i < 5; ++i)  // beyond the 5th, the Ritz values are lower bounds only
    EXPECT_NEAR(a.summary.singular_values[i], b.summary.singular_values[i], 1e-9 * b.summary.singular_values[0]);
  ExpectExact(EvaluatePlanarSolution(a.solution, b.solution), "subspace vs svd");
}

TEST(PlanarSolver, MinimalCaseOneCameraTwoPoints) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    PlanarSceneOptions o;
    o.num_cameras = 1;
    o.num_points_per_camera = 2;
    o.num_frames = 14;
    o.seed = seed;
    const PlanarScene scene = MakePlanarScene(o);
    const Solved s = Solve(scene.problem);
    ASSERT_TRUE(s.summary.ok()) << StatusName(s.summary.status) << " " << s.summary.message;
    EXPECT_EQ(s.summary.num_columns, 4);
    ExpectExact(EvaluatePlanarSolution(s.solution, scene.truth), "1x2 seed " + std::to_string(seed));
  }
}

TEST(PlanarSolver, MinimalCaseTwoCamerasOnePointEach) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    PlanarSceneOptions o;
    o.num_cameras = 2;
    o.num_points_per_camera = 1;
    o.num_frames = 14;
    o.seed = seed;
    const PlanarScene scene = MakePlanarScene(o);
    const Solved s = Solve(scene.problem);
    ASSERT_TRUE(s.summary.ok()) << StatusName(s.summary.status) << " " << s.summary.message;
    ExpectExact(EvaluatePlanarSolution(s.solution, scene.truth), "2x1 seed " + std::to_string(seed));
  }
}

TEST(PlanarSolver, OneCameraInTheMotionPlaneAmongOthers) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 6;
  o.elevation_deg = {0.0, 30.0, 50.0};
  const PlanarScene scene = MakePlanarScene(o);
  const Solved s = Solve(scene.problem);
  ASSERT_TRUE(s.summary.ok()) << s.summary.message;
  ExpectExact(EvaluatePlanarSolution(s.solution, scene.truth), "in-plane camera");
}

TEST(PlanarSolver, CameraLookingAlongTheAxisNamesUnobservableHeights) {
  PlanarSceneOptions o;
  o.num_cameras = 2;
  o.num_points_per_camera = 8;
  o.elevation_deg = {90.0, 35.0};
  const PlanarScene scene = MakePlanarScene(o);
  const Solved s = Solve(scene.problem);
  ASSERT_TRUE(s.summary.ok()) << s.summary.message;
  EXPECT_FALSE(s.solution.cameras[0].heights_observable);
  EXPECT_TRUE(s.solution.cameras[1].heights_observable);
  bool named = false;
  for (const auto& a : s.summary.ambiguities)
    named |= a.kind == PlanarAmbiguity::kPointHeightsUnobservable && a.camera_id == "cam0";
  EXPECT_TRUE(named);
  EXPECT_LE(s.summary.rms_px, 1e-8);
  // Motion and cameras are exact; only cam0's point heights are not (they are set to 0).
  const PlanarErrors e = EvaluatePlanarSolution(s.solution, scene.truth);
  EXPECT_LE(e.angle_max_rad, kExact);
  EXPECT_LE(e.t_rel, kExact);
  // w = sqrt(lambda_max - lambda_min) e_min (A.7) turns round-off 1e-16 of two equal eigenvalues into 1e-8.
  EXPECT_LE(e.camera_rel, 1e-7);
  EXPECT_GT(e.points_rel, 1e-3);
}

TEST(PlanarSolver, NoiseFreeResultIsInvariantToPermutationsScalingAndImageOrigin) {
  PlanarSceneOptions o;
  o.num_cameras = 4;
  o.points_per_camera = {5, 1, 12, 3};
  o.num_frames = 40;
  o.noise_sigma_px = 0.3;  // with noise the result must still be the same estimate
  const PlanarScene scene = MakePlanarScene(o);
  const Solved ref = Solve(scene.problem);
  ASSERT_TRUE(ref.summary.ok()) << ref.summary.message;

  // Permute cameras and the points inside each camera.
  PlanarMotionProblem perm;
  perm.utimes = scene.problem.utimes;
  std::mt19937 rng(7);
  std::vector<int> order{2, 0, 3, 1};
  for (int k : order) {
    const auto& c = scene.problem.cameras[static_cast<std::size_t>(k)];
    PlanarCameraObservations pc;
    pc.id = c.id;
    std::vector<int> p(c.point_ids.size());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = static_cast<int>(i);
    std::shuffle(p.begin(), p.end(), rng);
    pc.W.resize(c.W.rows(), c.W.cols());
    for (std::size_t n = 0; n < p.size(); ++n) {
      pc.point_ids.push_back(c.point_ids[static_cast<std::size_t>(p[n])]);
      pc.W.col(static_cast<Eigen::Index>(2 * n)) = c.W.col(2 * p[n]);
      pc.W.col(static_cast<Eigen::Index>(2 * n + 1)) = c.W.col(2 * p[n] + 1);
    }
    perm.cameras.push_back(pc);
  }
  const Solved sp = Solve(perm);
  ASSERT_TRUE(sp.summary.ok());
  EXPECT_NEAR(sp.summary.rms_px, ref.summary.rms_px, 1e-9);
  ExpectExact(EvaluatePlanarSolution(sp.solution, ref.solution), "permuted");

  // Pixel units scaled by 3.7 and a different image origin per camera: same geometry up to the gauge, RMS scaled.
  PlanarMotionProblem moved = scene.problem;
  for (std::size_t k = 0; k < moved.cameras.size(); ++k) {
    Eigen::MatrixXd& W = moved.cameras[k].W;
    for (Eigen::Index j = 0; j < W.cols(); ++j) W.col(j) = 3.7 * W.col(j).array() + (j % 2 ? -80.0 : 250.0 + 10.0 * k);
  }
  const Solved sm = Solve(moved);
  ASSERT_TRUE(sm.summary.ok());
  EXPECT_NEAR(sm.summary.rms_px, 3.7 * ref.summary.rms_px, 1e-9);
  const PlanarErrors e = EvaluatePlanarSolution(sm.solution, ref.solution);
  EXPECT_LE(e.angle_max_rad, kExact);
  EXPECT_LE(e.t_rel, kExact);
  EXPECT_LE(e.points_rel, kExact);
  // Cameras differ by the pixel scaling only: after the gauge, C_moved = 3.7 C_ref.
  PlanarMotionSolution aligned;
  EvaluatePlanarSolution(sm.solution, ref.solution, &aligned);
  for (std::size_t k = 0; k < aligned.cameras.size(); ++k) {
    const Eigen::Matrix<double, 2, 3> Cr = ref.solution.cameras[k].P.leftCols<3>();
    EXPECT_LE((aligned.cameras[k].P.leftCols<3>() - 3.7 * Cr).norm(), 1e-8 * Cr.norm());
  }
}

TEST(PlanarSolver, SharedPointIdsFixThePerCameraAxisShift) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.points_per_camera = {6, 4, 3};
  o.shared_point_ids = true;  // camera k sees the first N_k of the same 6 object points (different centroids)
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionOptions opt;
  const Solved off = Solve(scene.problem, opt);
  opt.use_shared_point_ids = true;
  const Solved on = Solve(scene.problem, opt);
  ASSERT_TRUE(off.summary.ok() && on.summary.ok());
  EXPECT_FALSE(off.summary.ambiguities.empty());
  for (const auto& a : on.summary.ambiguities) EXPECT_NE(a.kind, PlanarAmbiguity::kAxisTranslationPerCamera);
  EXPECT_LE(on.summary.rms_px, 1e-8);
  ExpectExact(EvaluatePlanarSolution(on.solution, scene.truth), "shared ids");
  // The same id now has the same 3-D point in every camera (it did not, in general, with the option off).
  double off_gap = 0.0;
  for (int k = 1; k < 3; ++k) {
    const Eigen::Index n = on.solution.cameras[k].points.cols();
    EXPECT_LE((on.solution.cameras[k].points - on.solution.cameras[0].points.leftCols(n)).norm(), 1e-9);
    off_gap = std::max(off_gap, (off.solution.cameras[k].points - off.solution.cameras[0].points.leftCols(n)).norm());
  }
  EXPECT_GT(off_gap, 1e-6);
}

TEST(PlanarEval, RecoversARandomGaugeExactly) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 7;
  const PlanarScene scene = MakePlanarScene(o);
  for (int eps : {1, -1}) {
    PlanarGauge g;
    g.eps = eps;
    g.phi = 0.7;
    g.A_S = (1.9 * Eigen::Matrix2d::Identity() + 0.4 * (Eigen::Matrix2d() << 0, -1, 1, 0).finished()) *
            Eigen::Vector2d(1, eps).asDiagonal();
    g.d_S = Eigen::Vector2d(0.3, -2.0);
    g.d_P = Eigen::Vector2d(5.0, 1.0);
    g.eps_k = {1, -1, 1};
    g.beta_k = {0.5, -1.0, 2.0};
    PlanarMotionSolution moved = scene.truth;
    ApplyGauge(g, &moved);
    // The gauge is image preserving.
    PlanarMotionProblem p;
    RenderAffine(moved, 0.0, 1, &p);
    for (std::size_t k = 0; k < p.cameras.size(); ++k)
      EXPECT_LE((p.cameras[k].W - scene.problem.cameras[k].W).cwiseAbs().maxCoeff(), 1e-9);
    const PlanarErrors e = EvaluatePlanarSolution(moved, scene.truth);
    EXPECT_EQ(e.eps, eps);
    ExpectExact(e, "gauge eps " + std::to_string(eps));
    // And the errors are not blind: a perturbed estimate is scored as such.
    moved.angle[5] += 0.01;
    EXPECT_GT(EvaluatePlanarSolution(moved, scene.truth).angle_max_rad, 0.005);
  }
}

}  // namespace
}  // namespace rigrecon::planar
