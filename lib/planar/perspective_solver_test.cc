// Perspective planar-motion solver (docs/math.md §D.1): exact recovery on noise-free near / wide / distorted rigs,
// the ML bound with noise, metric scale from tags, degeneracy judged in the perspective model.
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "planar/perspective_eval.h"
#include "planar/perspective_scene.h"
#include "planar/perspective_solver.h"

namespace rigrecon::planar {
namespace {

struct Case {
  int K, N, F;
  double distance, fov;
  SceneLens lens;
  SceneMotion motion;
  uint32_t seed;
};

PerspectiveSceneOptions Options(const Case& c) {
  PerspectiveSceneOptions o;
  o.num_cameras = c.K;
  o.num_points_per_camera = c.N;
  o.num_frames = c.F;
  o.camera_distance = c.distance;
  o.fov_deg = c.fov;
  o.lens = c.lens;
  o.motion = c.motion;
  o.seed = c.seed;
  return o;
}

TEST(PerspectiveSolver, NoiseFreeSweep) {
  const Case cases[] = {
      {4, 10, 60, 3.3, 120, SceneLens::kEquidistant, SceneMotion::kSpread, 1},
      {3, 8, 80, 4.0, 100, SceneLens::kRadtan, SceneMotion::kSmooth, 2},
      {2, 20, 40, 5.0, 90, SceneLens::kMixed, SceneMotion::kSpread, 3},
      {6, 1, 120, 6.0, 80, SceneLens::kRadtan, SceneMotion::kSmooth, 4},
      {5, 4, 300, 8.0, 70, SceneLens::kMixed, SceneMotion::kSpread, 5},
      {2, 3, 100, 12.0, 60, SceneLens::kRadtan, SceneMotion::kSmooth, 6},
      {4, 20, 60, 4.0, 110, SceneLens::kEquidistant, SceneMotion::kSpread, 7},
      {3, 2, 150, 10.0, 60, SceneLens::kPinhole, SceneMotion::kSpread, 8},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    const PerspectiveScene scene = MakePerspectiveScene(Options(c));
    EXPECT_LE(scene.max_image_excursion, 1.0);
    PerspectivePlanarSolution sol;
    PerspectivePlanarSummary sum;
    const bool ok = SolvePerspectivePlanarMotion(scene.problem, {}, &sol, &sum);
    std::printf("%s\n", sum.BriefReport().c_str());
    ASSERT_TRUE(ok) << sum.message;
    const PerspectiveErrors e = EvaluatePerspectiveSolution(sol, scene.truth);
    ASSERT_TRUE(e.valid) << e.message;
    std::printf("  excursion %.2f  angle %.2e t %.2e pts %.2e cam %.2e deg pos %.2e\n", scene.max_image_excursion,
                e.angle_max_rad, e.t_rel, e.points_rel, e.camera_orientation_max_deg, e.camera_position_rel_max);
    EXPECT_LE(e.angle_max_rad, 1e-6);
    EXPECT_LE(e.t_rel, 1e-6);
    EXPECT_LE(e.points_rel, 1e-6);
    EXPECT_LE(e.camera_orientation_max_deg * M_PI / 180.0, 1e-6);
    EXPECT_LE(e.camera_position_rel_max, 1e-6);
  }
}

// sigma = 0.5 px: the solver reaches the optimum that a bundle adjustment started from the truth finds, and the
// optimum is within the bounds; errors scale linearly with sigma.
TEST(PerspectiveSolver, NoiseAgainstTruthStartedOptimum) {
  const Case cases[] = {
      {4, 20, 60, 4.0, 100, SceneLens::kMixed, SceneMotion::kSpread, 11},
      {3, 10, 100, 6.0, 80, SceneLens::kRadtan, SceneMotion::kSpread, 12},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    PerspectiveSceneOptions o = Options(c);
    o.noise_sigma_px = 0.5;
    const PerspectiveScene scene = MakePerspectiveScene(o);
    PerspectivePlanarSolution sol;
    PerspectivePlanarSummary sum;
    ASSERT_TRUE(SolvePerspectivePlanarMotion(scene.problem, {}, &sol, &sum)) << sum.message;
    PerspectivePlanarSolution ref = scene.truth;
    PerspectiveRefineReport rep;
    ASSERT_TRUE(RefinePerspectivePlanarMotion(scene.problem, {}, 100, &ref, &rep)) << rep.message;
    const double truth_rms = PerspectiveReprojectionRms(scene.problem, scene.truth);
    std::printf("rms %.6f, from truth %.6f, truth %.6f\n", sum.rms_px, rep.final_rms_px, truth_rms);
    EXPECT_LE(sum.rms_px, 1.01 * rep.final_rms_px);
    EXPECT_LE(sum.rms_px, truth_rms);
    const PerspectiveErrors e = EvaluatePerspectiveSolution(sol, scene.truth);
    ASSERT_TRUE(e.valid);
    std::printf("  angle %.3f deg, cam %.3f deg, pos %.4f\n", e.angle_max_rad * 180 / M_PI, e.camera_orientation_max_deg,
                e.camera_position_rel_max);
    EXPECT_LE(e.camera_orientation_max_deg, 0.5);
    EXPECT_LE(e.camera_position_rel_max, 0.01);
    EXPECT_LE(e.angle_max_rad * 180.0 / M_PI, 0.75);
    // Linear in sigma: the same noise pattern at sigma / 4 gives errors ~1/4 (the optimum moves linearly).
    PerspectiveScene quarter = scene;
    RenderPerspective(scene.truth, 0.125, c.seed, &quarter.problem);
    PerspectivePlanarSolution sq;
    ASSERT_TRUE(SolvePerspectivePlanarMotion(quarter.problem, {}, &sq, &sum)) << sum.message;
    const PerspectiveErrors eq = EvaluatePerspectiveSolution(sq, scene.truth);
    const double ratio_angle = e.angle_rms_rad / eq.angle_rms_rad, ratio_pts = e.points_rel / eq.points_rel;
    std::printf("  ratios (expect 4): angle %.3f points %.3f\n", ratio_angle, ratio_pts);
    EXPECT_NEAR(ratio_angle, 4.0, 0.4);
    EXPECT_NEAR(ratio_pts, 4.0, 0.4);
  }
}

// The gauge (docs/math.md §D.1 "Gauge in the solver"): a refinement from a perturbed start keeps every held
// coordinate at its start value (frame 0's pose, camera 0's centre and yaw, every camera's height, one coordinate
// of the farthest frame) while the rest moves, reaches the optimum of a start at the truth, and runs Ceres'
// fixed-size Schur kernels (every block 3-dimensional: the gauge is not made of subset manifolds).
TEST(PerspectiveSolver, GaugeHeldWithFixedSizeSchurKernels) {
  // 20 points per camera: the points are eliminated, the scale held by the far frame's coordinate; 3 points per
  // camera (as on the table rig's windows): the poses are eliminated, the scale held by a camera centre's.
  for (const int points : {20, 3}) {
    SCOPED_TRACE(std::to_string(points) + " points per camera");
    PerspectiveSceneOptions o = Options({4, points, 60, 4.0, 100, SceneLens::kMixed, SceneMotion::kSpread, 21});
    o.noise_sigma_px = 0.5;
    const PerspectiveScene scene = MakePerspectiveScene(o);
    PerspectivePlanarSolution from_truth = scene.truth;
    PerspectiveRefineReport rep;
    ASSERT_TRUE(RefinePerspectivePlanarMotion(scene.problem, {}, 100, &from_truth, &rep)) << rep.message;
    EXPECT_EQ(rep.schur_structure, "2,3,3");

    // Perturb everything but the gauge.
    PerspectivePlanarSolution start = from_truth;
    for (Eigen::Index f = 1; f < start.angle.size(); ++f) {
      start.angle[f] += 0.002 * std::sin(3.0 * static_cast<double>(f));
      start.t.col(f) += 0.003 * Eigen::Vector2d(std::cos(static_cast<double>(f)), std::sin(2.0 * static_cast<double>(f)));
    }
    auto centre = [](const PerspectiveCameraSolution& c) -> Eigen::Vector3d {
      return -c.T_camera_rig.topLeftCorner<3, 3>().transpose() * c.T_camera_rig.topRightCorner<3, 1>();
    };
    for (std::size_t k = 1; k < start.cameras.size(); ++k) {
      auto& T = start.cameras[k].T_camera_rig;
      const Eigen::Vector3d C = centre(start.cameras[k]) + Eigen::Vector3d(0.01, -0.02, 0.0);
      T.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>() * Eigen::AngleAxisd(0.003, Eigen::Vector3d(1, 2, 3).normalized());
      T.topRightCorner<3, 1>() = -T.topLeftCorner<3, 3>() * C;
      start.cameras[k].points.array() += 0.002;
    }
    Eigen::Index far = 1;
    for (Eigen::Index f = 1; f < start.angle.size(); ++f)
      if ((start.t.col(f) - start.t.col(0)).norm() > (start.t.col(far) - start.t.col(0)).norm()) far = f;
    const Eigen::Vector2d d_far = start.t.col(far) - start.t.col(0);
    const int far_c = std::abs(d_far.x()) >= std::abs(d_far.y()) ? 0 : 1;
    std::size_t cam = 1;
    int cam_c = 0;
    for (std::size_t k = 1; k < start.cameras.size(); ++k)
      for (int c = 0; c < 2; ++c)
        if (std::abs(centre(start.cameras[k])[c] - centre(start.cameras[0])[c]) >
            std::abs(centre(start.cameras[cam])[cam_c] - centre(start.cameras[0])[cam_c])) {
          cam = k;
          cam_c = c;
        }

    PerspectivePlanarSolution sol = start;
    ASSERT_TRUE(RefinePerspectivePlanarMotion(scene.problem, {}, 100, &sol, &rep)) << rep.message;
    EXPECT_EQ(rep.schur_structure, "2,3,3");
    EXPECT_GT(rep.initial_rms_px, 2.0 * rep.final_rms_px);  // the start was off, the refinement moved it
    EXPECT_NEAR(rep.final_rms_px, PerspectiveReprojectionRms(scene.problem, from_truth), 1e-6);
    EXPECT_EQ(sol.angle[0], start.angle[0]);
    EXPECT_EQ(sol.t.col(0), start.t.col(0));
    EXPECT_LE((centre(sol.cameras[0]) - centre(start.cameras[0])).norm(), 1e-12);
    for (std::size_t k = 0; k < sol.cameras.size(); ++k)
      EXPECT_NEAR(centre(sol.cameras[k]).z(), centre(start.cameras[k]).z(), 1e-9) << "camera " << k;
    if (points == 20) {
      EXPECT_NEAR(sol.t(far_c, far), start.t(far_c, far), 1e-9);
    } else {
      EXPECT_NEAR(centre(sol.cameras[cam])[cam_c], centre(start.cameras[cam])[cam_c], 1e-9);
    }
    // Camera 0's rotation about the axis (e3 in the rig frame): its optical axis' azimuth is held.
    auto azimuth = [](const PerspectiveCameraSolution& c) {
      const Eigen::Vector3d z = c.T_camera_rig.topLeftCorner<3, 3>().row(2).transpose();  // optical axis in rig
      return std::atan2(z.y(), z.x());
    };
    EXPECT_NEAR(azimuth(sol.cameras[0]), azimuth(start.cameras[0]), 1e-6);
    // ... and the rest moved: camera 1's centre in the plane.
    EXPECT_GT((centre(sol.cameras[1]) - centre(start.cameras[1])).head<2>().norm(), 1e-3);
  }
}

// Tag corners: metres from the tag size; generic ids: arbitrary units, said so.
TEST(PerspectiveSolver, MetricScaleFromTags) {
  PerspectiveSceneOptions o;
  o.num_cameras = 3;
  o.num_tags_per_camera = 2;
  o.num_frames = 60;
  o.camera_distance = 5.0;
  o.fov_deg = 90;
  o.seed = 21;
  const PerspectiveScene scene = MakePerspectiveScene(o);
  ASSERT_GT(scene.problem.tag_size, 0.0);
  PerspectivePlanarSolution sol;
  PerspectivePlanarSummary sum;
  ASSERT_TRUE(SolvePerspectivePlanarMotion(scene.problem, {}, &sol, &sum)) << sum.message;
  EXPECT_EQ(sol.units, "m");
  EXPECT_LT(sum.metric_scale_residual, 1e-9);
  const PerspectiveErrors e = EvaluatePerspectiveSolution(sol, scene.truth, /*fixed_scale=*/true);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.scale, 1.0, 1e-9);
  EXPECT_LT(e.camera_position_max, 1e-9);  // metres
  EXPECT_LT(e.points_rms, 1e-9);
  EXPECT_GT(MinimumDepth(sol), 0.0);

  PerspectivePlanarProblem generic = scene.problem;
  generic.tag_size = 0.0;
  ASSERT_TRUE(SolvePerspectivePlanarMotion(generic, {}, &sol, &sum)) << sum.message;
  EXPECT_EQ(sol.units, "arbitrary");
}

// Degeneracy in the perspective model: a near rig whose object turns is never told it does not rotate; an
// object that only translates is.
TEST(PerspectiveSolver, DegeneracyJudgedInThePerspectiveModel) {
  for (uint32_t seed : {31u, 32u}) {
    PerspectiveSceneOptions o;
    o.num_cameras = 4;
    o.num_points_per_camera = 8;
    o.num_frames = 60;
    o.camera_distance = 5.0;
    o.fov_deg = 90;
    o.noise_sigma_px = 0.5;
    o.seed = seed;
    PerspectivePlanarSolution sol;
    PerspectivePlanarSummary sum;
    const PerspectiveScene turning = MakePerspectiveScene(o);
    EXPECT_TRUE(SolvePerspectivePlanarMotion(turning.problem, {}, &sol, &sum)) << sum.message;
    o.motion = SceneMotion::kPureTranslation;
    const PerspectiveScene translating = MakePerspectiveScene(o);
    EXPECT_FALSE(SolvePerspectivePlanarMotion(translating.problem, {}, &sol, &sum));
    EXPECT_NE(sum.status, PlanarMotionStatus::kOk) << sum.message;
    std::printf("pure translation: %s\n", sum.BriefReport().c_str());
  }
}

}  // namespace
}  // namespace rigrecon::planar
