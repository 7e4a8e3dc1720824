// The perspective model inside the one planar pipeline (planar_pipeline.h, docs/math.md §D.3): dispatch, the
// result's perspective cameras, the warm start, the gauge acting on perspective cameras, the model choice.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "common/check.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_scene.h"
#include "planar/perspective_window.h"
#include "planar/planar_alignment.h"
#include "planar/planar_pipeline.h"

namespace rigrecon::planar {
namespace {

PerspectiveScene Scene(double sigma, uint32_t seed, int tags = 0) {
  PerspectiveSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 8;
  o.num_tags_per_camera = tags;
  o.num_frames = 60;
  o.camera_distance = 5.0;
  o.fov_deg = 90.0;
  o.lens = SceneLens::kMixed;
  o.noise_sigma_px = sigma;
  o.seed = seed;
  return MakePerspectiveScene(o);
}

PlanarPipelineOptions PerspectiveOptions(const PerspectiveScene& scene) {
  PlanarPipelineOptions o;
  o.camera_model = PlanarCameraModel::kPerspective;
  for (std::size_t k = 0; k < scene.problem.intrinsics.size(); ++k)
    o.intrinsics[scene.problem.observations.cameras[k].id] = scene.problem.intrinsics[k];
  o.tag_size = scene.problem.tag_size;
  o.Check();
  return o;
}

PerspectiveErrors Score(const PlanarResult& r, const PerspectiveScene& scene, bool fixed_scale = false) {
  PerspectivePlanarSolution est;
  std::vector<camera::CameraModel> intrinsics;
  EXPECT_TRUE(ToPerspectiveSolution(r.solution, &est, &intrinsics));
  EXPECT_EQ(intrinsics, scene.problem.intrinsics);
  return EvaluatePerspectiveSolution(est, scene.truth, fixed_scale);
}

TEST(PerspectivePipeline, DispatchesAndCarriesThePerspectiveCameras) {
  const PerspectiveScene scene = Scene(0.0, 3);
  const PlanarResult r = SolvePlanarWindow(scene.problem.observations, PerspectiveOptions(scene));
  std::printf("%s\n", r.BriefReport().c_str());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.model, PlanarCameraModel::kPerspective);
  EXPECT_EQ(r.units, "arbitrary");
  ASSERT_TRUE(r.perspective.has_value());
  EXPECT_LT(r.rms_px, 1e-6);
  ASSERT_EQ(r.solution.cameras.size(), 3u);
  for (const auto& c : r.solution.cameras) {
    ASSERT_TRUE(c.perspective.has_value()) << c.id;
    EXPECT_GT(c.rho, 0.0);
    EXPECT_TRUE(c.P.allFinite());
  }
  const PerspectiveErrors e = Score(r, scene);
  ASSERT_TRUE(e.valid) << e.message;
  EXPECT_LE(e.angle_max_rad, 1e-6);
  EXPECT_LE(e.t_rel, 1e-6);
  EXPECT_LE(e.points_rel, 1e-6);
  EXPECT_LE(e.camera_orientation_max_deg * M_PI / 180.0, 1e-6);
  EXPECT_LE(e.camera_position_rel_max, 1e-6);
}

TEST(PerspectivePipeline, MetricUnitsFromTheTagSize) {
  const PerspectiveScene scene = Scene(0.0, 21, /*tags=*/2);
  const PlanarResult r = SolvePlanarWindow(scene.problem.observations, PerspectiveOptions(scene));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.units, "m");
  const PerspectiveErrors e = Score(r, scene, /*fixed_scale=*/true);
  ASSERT_TRUE(e.valid) << e.message;
  EXPECT_LT(e.camera_position_max, 1e-9);  // metres
}

// The affine approximation images the linearisation point exactly and the camera's points to first order.
TEST(PerspectivePipeline, AffineApproximationIsFirstOrder) {
  const PerspectiveScene scene = Scene(0.0, 4);
  const PlanarMotionSolution s = FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
  for (const auto& c : s.cameras) {
    const Eigen::Matrix4d& T = c.perspective->T_camera_rig;
    const Eigen::Vector3d centre = -T.topLeftCorner<3, 3>().transpose() * T.topRightCorner<3, 1>();
    const Eigen::Vector3d axis = T.block<1, 3>(2, 0).transpose();
    const Eigen::Vector3d X0 = centre + 0.8 * axis;
    PlanarCameraSolution a = c;
    PerspectiveAffineApproximation(0.8, &a);
    const Eigen::Vector2d u0 = c.perspective->intrinsics.Project(T.topLeftCorner<3, 3>() * X0 + T.topRightCorner<3, 1>());
    EXPECT_LT((a.P.leftCols<3>() * X0 + a.P.col(3) - u0).norm(), 1e-9);
    const Eigen::Vector3d d = 1e-4 * Eigen::Vector3d(0.3, -0.5, 0.2);
    const Eigen::Vector3d X1 = X0 + d;
    const Eigen::Vector2d u1 = c.perspective->intrinsics.Project(T.topLeftCorner<3, 3>() * X1 + T.topRightCorner<3, 1>());
    EXPECT_LT((a.P.leftCols<3>() * X1 + a.P.col(3) - u1).norm(), 1e-3 * (u1 - u0).norm());
  }
}

// A proper gauge acts on T_camera_rig so that every image is unchanged; a mirror drops the perspective part.
TEST(PerspectivePipeline, GaugeKeepsPerspectiveImages) {
  const PerspectiveScene scene = Scene(0.0, 5);
  PlanarMotionSolution s = FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
  PlanarGauge g;
  g.phi = 0.4;
  g.A_S = 1.7 * PlanarRotation(-0.9);
  g.d_S = Eigen::Vector2d(0.2, -0.1);
  g.d_P = Eigen::Vector2d(-0.3, 0.5);
  g.eps_k = {1, 1, 1};
  g.beta_k = {0.1, -0.2, 0.3};
  ApplyGauge(g, &s);
  PerspectivePlanarSolution back;
  std::vector<camera::CameraModel> intrinsics;
  ASSERT_TRUE(ToPerspectiveSolution(s, &back, &intrinsics));
  EXPECT_LT(PerspectiveReprojectionRms(scene.problem, back), 1e-9);
  g.eps = -1;
  ApplyGauge(g, &s);
  for (const auto& c : s.cameras) EXPECT_FALSE(c.perspective.has_value());
}

// The service's alignment of a window onto the rig estimate (planar_alignment.h) uses the perspective poses: a
// window in a random proper gauge is mapped back exactly, also with only one camera in common.
TEST(PerspectivePipeline, AlignmentToTheRigIsExact) {
  const PerspectiveScene scene = Scene(0.0, 8);
  const PlanarMotionSolution truth = FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
  std::map<std::string, PlanarCameraSolution> rig;
  for (const auto& c : truth.cameras) rig[c.id] = c;
  PlanarMotionSolution w = truth;
  PlanarGauge g;
  g.phi = -0.7;
  g.A_S = 2.3 * PlanarRotation(1.2);
  g.d_S = Eigen::Vector2d(-0.4, 0.3);
  g.d_P = Eigen::Vector2d(0.6, -0.8);
  g.eps_k = {1, 1, 1};
  g.beta_k = {0.2, -0.5, 0.1};
  ApplyGauge(g, &w);
  for (bool one_camera : {false, true}) {
    std::map<std::string, PlanarCameraSolution> ref = rig;
    if (one_camera) ref.erase(truth.cameras[1].id), ref.erase(truth.cameras[2].id);
    const PlanarAlignment al = AlignToReference(w, ref);
    ASSERT_TRUE(al.ok) << al.message;
    EXPECT_LT(al.camera_rel_error, 1e-9);
    PlanarMotionSolution back = w;
    ApplyGauge(al.gauge, &back);
    for (std::size_t k = 0; k < back.cameras.size(); ++k) {
      if (!ref.count(back.cameras[k].id)) continue;
      EXPECT_LT((back.cameras[k].perspective->T_camera_rig - truth.cameras[k].perspective->T_camera_rig).norm(), 1e-9);
      EXPECT_LT((back.cameras[k].points - truth.cameras[k].points).norm(), 1e-9);
    }
    EXPECT_LT((back.t - truth.t).norm(), 1e-9);
    EXPECT_LT((back.angle - truth.angle).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// Live: a warm start in another gauge (as the rig estimate is), with a point it does not know yet, is refined
// alone and accepted; a warm start far off falls back to the cold solve.
TEST(PerspectivePipeline, WarmStart) {
  const PerspectiveScene scene = Scene(0.5, 6);
  PlanarPipelineOptions o = PerspectiveOptions(scene);
  o.refine = true;
  PlanarMotionSolution initial = FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
  PlanarGauge g;
  g.phi = 1.1;
  g.A_S = 0.6 * PlanarRotation(0.3);
  g.d_P = Eigen::Vector2d(0.5, 0.2);
  g.eps_k = {1, 1, 1};
  g.beta_k = {0.0, 0.1, -0.1};
  ApplyGauge(g, &initial);
  // Camera 1 does not know its point 0 yet (a tag just came into view): triangulated from the window.
  auto& c1 = initial.cameras[1];
  c1.point_ids.erase(c1.point_ids.begin());
  c1.points = Eigen::Matrix3Xd(c1.points.rightCols(c1.points.cols() - 1));
  o.initial = initial;
  const PlanarResult warm = SolvePlanarWindow(scene.problem.observations, o);
  std::printf("%s\n", warm.BriefReport().c_str());
  ASSERT_TRUE(warm.ok()) << warm.message;
  EXPECT_EQ(warm.refined_from, PlanarRefinedFrom::kWarmStart);
  EXPECT_FALSE(warm.perspective.has_value());  // no cold solve
  o.initial.reset();
  const PlanarResult cold = SolvePlanarWindow(scene.problem.observations, o);
  ASSERT_TRUE(cold.ok()) << cold.message;
  EXPECT_NEAR(warm.rms_px, cold.rms_px, 1e-6 * cold.rms_px);
  // A warm start with the cameras' poses scrambled: rejected, the cold solve answers.
  PlanarMotionSolution bad = initial;
  for (auto& c : bad.cameras) c.perspective->T_camera_rig.topLeftCorner<3, 3>() *= -1.0;
  for (auto& c : bad.cameras) c.perspective->T_camera_rig.col(2).head<3>() *= -1.0;  // keep det +1
  o.initial = bad;
  const PlanarResult fallback = SolvePlanarWindow(scene.problem.observations, o);
  ASSERT_TRUE(fallback.ok()) << fallback.message;
  EXPECT_NE(fallback.refined_from, PlanarRefinedFrom::kWarmStart);
  EXPECT_NEAR(fallback.rms_px, cold.rms_px, 1e-6 * cold.rms_px);
}

TEST(PerspectivePipeline, MissingIntrinsicsIsInvalidInput) {
  const PerspectiveScene scene = Scene(0.0, 7);
  PlanarPipelineOptions o = PerspectiveOptions(scene);
  o.intrinsics.erase(scene.problem.observations.cameras[1].id);
  const PlanarResult r = SolvePlanarWindow(scene.problem.observations, o);
  EXPECT_EQ(r.status, PlanarMotionStatus::kInvalidInput);
  EXPECT_NE(r.message.find(scene.problem.observations.cameras[1].id), std::string::npos) << r.message;
  EXPECT_TRUE(r.solution.cameras.empty());
}

TEST(PerspectivePipeline, ChooseCameraModel) {
  io::Observations obs;
  obs.cameras = {{"a", 640, 480, Eigen::Vector4d(500, 500, 320, 240), {}}, {"b", 640, 480, std::nullopt, {}}};
  obs.frames = {{0, "a", {}}, {0, "b", {}}};
  EXPECT_EQ(ChooseCameraModel("auto", obs), PlanarCameraModel::kAffine);
  EXPECT_EQ(ChooseCameraModel("affine", obs), PlanarCameraModel::kAffine);
  try {
    ChooseCameraModel("perspective", obs);
    ADD_FAILURE() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'b'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ChooseCameraModel("fisheye", obs), InputError);
  obs.frames.pop_back();  // camera b has no frames: it does not count
  EXPECT_EQ(ChooseCameraModel("auto", obs), PlanarCameraModel::kPerspective);
  EXPECT_EQ(IntrinsicsOf(obs).size(), 1u);
}

}  // namespace
}  // namespace rigrecon::planar
