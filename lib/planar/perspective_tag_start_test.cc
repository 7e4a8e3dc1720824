// The tag-pose start of the perspective solver (perspective_tag_start.h, docs/math.md §D.3): exact on noise-free
// near / wide / distorted rigs, close with noise, clear refusals, and the table-rig window whose affine starts all
// end in a local minimum.
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "io/observations.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_scene.h"
#include "planar/perspective_solver.h"
#include "planar/perspective_tag_start.h"
#include "planar/planar_pipeline.h"

namespace rigrecon::planar {
namespace {

struct Case {
  int K, tags, F;
  double distance, fov;
  SceneLens lens;
  SceneMotion motion;
  uint32_t seed;
};

PerspectiveScene Scene(const Case& c, double sigma) {
  PerspectiveSceneOptions o;
  o.num_cameras = c.K;
  o.num_tags_per_camera = c.tags;
  o.num_frames = c.F;
  o.camera_distance = c.distance;
  o.fov_deg = c.fov;
  o.lens = c.lens;
  o.motion = c.motion;
  o.noise_sigma_px = sigma;
  o.seed = c.seed;
  return MakePerspectiveScene(o);
}

PerspectiveErrors StartErrors(const PerspectiveScene& scene, PerspectivePlanarSolution* start) {
  PlanarMotionProblem normalised;
  std::string why;
  EXPECT_TRUE(UndistortTracks(scene.problem, &normalised, &why)) << why;
  EXPECT_TRUE(TagPoseStart(normalised, scene.problem.tag_size, start, &why)) << why;
  return EvaluatePerspectiveSolution(*start, scene.truth, /*fixed_scale=*/true);
}

const Case kCases[] = {
    {4, 1, 60, 3.5, 110, SceneLens::kEquidistant, SceneMotion::kSmooth, 1},
    {3, 2, 80, 4.0, 100, SceneLens::kRadtan, SceneMotion::kSpread, 2},
    {2, 3, 40, 5.0, 90, SceneLens::kMixed, SceneMotion::kSmooth, 3},
    {6, 1, 120, 6.0, 80, SceneLens::kRadtan, SceneMotion::kSpread, 4},
    {5, 2, 300, 8.0, 70, SceneLens::kMixed, SceneMotion::kSmooth, 5},
    {2, 1, 100, 12.0, 60, SceneLens::kPinhole, SceneMotion::kSpread, 6},
};

TEST(TagPoseStart, NoiseFreeExact) {
  for (const Case& c : kCases) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    const PerspectiveScene scene = Scene(c, 0.0);
    PerspectivePlanarSolution start;
    const PerspectiveErrors e = StartErrors(scene, &start);
    ASSERT_TRUE(e.valid) << e.message;
    std::printf("seed %u: angle %.2e t_rel %.2e pts_rel %.2e cam %.2e deg pos_rel %.2e scale %.12f\n", c.seed,
                e.angle_max_rad, e.t_rel, e.points_rel, e.camera_orientation_max_deg, e.camera_position_rel_max,
                e.scale);
    EXPECT_LT(e.angle_max_rad, 1e-9);
    EXPECT_LT(e.t_rel, 1e-9);
    EXPECT_LT(e.points_rel, 1e-9);
    EXPECT_LT(e.camera_orientation_max_deg, 1e-7);
    EXPECT_LT(e.camera_position_rel_max, 1e-9);
    EXPECT_NEAR(e.scale, 1.0, 1e-9);  // metres from the tag size
  }
}

// sigma = 0.5 px. Near cameras (3.5-5 object half-sizes, tags 35-65 px): the start is close to the truth. Every
// scene: the solver with the tag start ends at least as low as without it, at the optimum a bundle adjustment
// from the truth reaches. (Far, narrow cameras see the tags small, 20-30 px, where a square's tilt flips between
// frames: the start is poor there and the affine starts, exact in that regime, win; docs/math.md §D.3.)
TEST(TagPoseStart, NoisyStartIsCloseAndNeverHurts) {
  for (const Case& c : kCases) {
    SCOPED_TRACE("seed " + std::to_string(c.seed));
    const PerspectiveScene scene = Scene(c, 0.5);
    PerspectivePlanarSolution start;
    const PerspectiveErrors e = StartErrors(scene, &start);
    std::printf("seed %u: start angle %.2f deg t_rel %.3f pts_rel %.3f cam %.2f deg pos_rel %.3f\n", c.seed,
                e.angle_max_rad * 180 / M_PI, e.t_rel, e.points_rel, e.camera_orientation_max_deg,
                e.camera_position_rel_max);
    if (c.distance <= 5.0) {
      ASSERT_TRUE(e.valid) << e.message;
      EXPECT_LT(e.angle_max_rad * 180 / M_PI, 3.0);
      EXPECT_LT(e.camera_orientation_max_deg, 1.0);
      EXPECT_LT(e.camera_position_rel_max, 0.1);
    }
    PerspectivePlanarSolution from_truth = scene.truth;
    PerspectiveRefineReport ref;
    ASSERT_TRUE(RefinePerspectivePlanarMotion(scene.problem, {}, 100, &from_truth, &ref)) << ref.message;
    double rms[2] = {0.0, 0.0};
    for (int with : {0, 1}) {
      PerspectivePlanarOptions o;
      o.try_tag_start = with == 1;
      PerspectivePlanarSolution sol;
      PerspectivePlanarSummary sum;
      ASSERT_TRUE(SolvePerspectivePlanarMotion(scene.problem, o, &sol, &sum)) << sum.message;
      rms[with] = sum.rms_px;
      std::printf("  %s\n", sum.BriefReport().c_str());
    }
    std::printf("  rms %.6f px (without the tag start %.6f, from the truth %.6f)\n", rms[1], rms[0], ref.final_rms_px);
    EXPECT_LE(rms[1], rms[0] * (1.0 + 1e-6));
    EXPECT_LE(rms[1], ref.final_rms_px * 1.01);
  }
}

TEST(TagPoseStart, RefusesACameraWithoutACompleteTag) {
  PerspectiveSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 8;  // generic point ids
  const PerspectiveScene generic = MakePerspectiveScene(o);
  PlanarMotionProblem normalised;
  std::string why;
  ASSERT_TRUE(UndistortTracks(generic.problem, &normalised, &why)) << why;
  PerspectivePlanarSolution start;
  EXPECT_FALSE(TagPoseStart(normalised, 0.1, &start, &why));
  EXPECT_NE(why.find("camera '"), std::string::npos) << why;
  EXPECT_NE(why.find("no complete tag"), std::string::npos) << why;

  // One corner of camera 1's only tag missing: that camera has no complete tag.
  o.num_tags_per_camera = 1;
  PerspectiveScene tags = MakePerspectiveScene(o);
  ASSERT_TRUE(UndistortTracks(tags.problem, &normalised, &why)) << why;
  auto& c1 = normalised.cameras[1];
  c1.point_ids.pop_back();
  c1.W.conservativeResize(Eigen::NoChange, c1.W.cols() - 2);
  EXPECT_FALSE(TagPoseStart(normalised, tags.problem.tag_size, &start, &why));
  EXPECT_NE(why.find("'" + c1.id + "'"), std::string::npos) << why;
  EXPECT_FALSE(TagPoseStart(PlanarMotionProblem{}, 0.1, &start, &why));
}

// A window of the table rig (rigrecon-synth --preset table, sigma = 0.2 px, seed 1) as the service saw it at
// start-up when its tag log began 8 events late: every affine start ends in the same local minimum (9.75 px,
// published as OK before this start existed); from the tags' poses the solve reaches the noise floor
// (sqrt(2) 0.2 = 0.28 px).
TEST(TagPoseStart, TableRigStartUpWindowLeavesTheAffineLocalMinimum) {
  const io::Observations obs =
      io::ReadObservations(std::string(RIGRECON_SOURCE_DIR) + "/tests/data/planar/table_cold_window.json");
  const PlanarProblemBuild build = BuildPlanarProblem(obs);
  PerspectivePlanarProblem p;
  p.observations = build.problem;
  p.tag_size = 0.2;
  const auto intrinsics = IntrinsicsOf(obs);
  for (const auto& c : p.observations.cameras) p.intrinsics.push_back(intrinsics.at(c.id));
  ASSERT_EQ(p.observations.cameras.size(), 4u);
  ASSERT_EQ(p.observations.utimes.size(), 46u);

  PerspectivePlanarOptions without;
  without.try_tag_start = false;
  PerspectivePlanarSolution a, b;
  PerspectivePlanarSummary sa, sb;
  ASSERT_TRUE(SolvePerspectivePlanarMotion(p, without, &a, &sa)) << sa.message;
  std::printf("without: %s\n", sa.BriefReport().c_str());
  EXPECT_GT(sa.rms_px, 5.0);  // the local minimum
  ASSERT_TRUE(SolvePerspectivePlanarMotion(p, {}, &b, &sb)) << sb.message;
  std::printf("with:    %s\n", sb.BriefReport().c_str());
  EXPECT_LT(sb.rms_px, 0.25);
  EXPECT_EQ(sb.best_start, sb.tag_start);
  EXPECT_EQ(b.units, "m");
}

}  // namespace
}  // namespace rigrecon::planar
