// Degenerate and unobservable inputs (docs/math.md §A.10, C.5): each returns its own status, with and without pixel
// noise, and generic noisy scenes do not raise false alarms.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "planar/planar_alignment.h"
#include "planar/planar_scene.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {
namespace {

PlanarMotionSummary SolveScene(const PlanarSceneOptions& o, const PlanarMotionOptions& opt = {}) {
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  const bool ok = SolvePlanarMotion(scene.problem, opt, &sol, &sum);
  EXPECT_EQ(ok, sum.ok());
  EXPECT_FALSE(sum.message.empty() && !ok);
  return sum;
}

PlanarSceneOptions Base(SceneMotion motion, double sigma, uint32_t seed) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 10;
  o.num_frames = 60;
  o.motion = motion;
  o.noise_sigma_px = sigma;
  o.seed = seed;
  return o;
}

TEST(PlanarDegenerate, TooFewPoints) {
  PlanarSceneOptions o = Base(SceneMotion::kSpread, 0.0, 1);
  o.num_cameras = 1;
  o.num_points_per_camera = 1;
  EXPECT_EQ(SolveScene(o).status, PlanarMotionStatus::kTooFewPoints);
  o.points_per_camera = {0};
  EXPECT_EQ(SolveScene(o).status, PlanarMotionStatus::kTooFewPoints);
}

TEST(PlanarDegenerate, TooFewFrames) {
  for (int F : {1, 5, 13}) {
    PlanarSceneOptions o = Base(SceneMotion::kSpread, 0.0, 1);
    o.num_frames = F;
    EXPECT_EQ(SolveScene(o).status, PlanarMotionStatus::kTooFewFrames) << F;
  }
  PlanarSceneOptions o = Base(SceneMotion::kSpread, 0.0, 1);
  o.num_frames = 14;
  EXPECT_EQ(SolveScene(o).status, PlanarMotionStatus::kOk);
}

TEST(PlanarDegenerate, InvalidInput) {
  const PlanarScene scene = MakePlanarScene(Base(SceneMotion::kSpread, 0.0, 1));
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  PlanarMotionProblem p = scene.problem;
  p.cameras[1].W(3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(SolvePlanarMotion(p, {}, &sol, &sum));
  EXPECT_EQ(sum.status, PlanarMotionStatus::kInvalidInput);
  p = scene.problem;
  p.cameras[0].point_ids.pop_back();
  EXPECT_FALSE(SolvePlanarMotion(p, {}, &sol, &sum));
  EXPECT_EQ(sum.status, PlanarMotionStatus::kInvalidInput);
  EXPECT_FALSE(SolvePlanarMotion(PlanarMotionProblem{}, {}, &sol, &sum));
  EXPECT_EQ(sum.status, PlanarMotionStatus::kInvalidInput);
}

// Rank-deficient motion (MATH C.5), noise-free and with noise where a plain rank test passes.
TEST(PlanarDegenerate, RankDeficientMotionWithAndWithoutNoise) {
  const std::pair<SceneMotion, PlanarMotionStatus> cases[] = {
      {SceneMotion::kPureTranslation, PlanarMotionStatus::kNoRotation},
      {SceneMotion::kFixedCentre, PlanarMotionStatus::kRotationWithoutFreeTranslation},
      {SceneMotion::kCircle, PlanarMotionStatus::kRotationWithoutFreeTranslation},
      {SceneMotion::kStraightLine, PlanarMotionStatus::kStraightLineTranslation},
  };
  for (const auto& [motion, status] : cases)
    for (double sigma : {0.0, 0.5, 2.0})
      for (int F : {20, 60, 300}) {
        PlanarSceneOptions o = Base(motion, sigma, static_cast<uint32_t>(F));
        o.num_frames = F;
        const PlanarMotionSummary s = SolveScene(o);
        EXPECT_EQ(s.status, status) << StatusName(status) << " sigma " << sigma << " F " << F << ": "
                                    << StatusName(s.status) << " " << s.message;
        EXPECT_LT(s.motion_rank, 5);
      }
}

TEST(PlanarDegenerate, TooFewDistinctAnglesWithAndWithoutNoise) {
  for (double sigma : {0.0, 0.5, 2.0})
    for (int F : {20, 60, 300}) {
      PlanarSceneOptions o = Base(SceneMotion::kFewAngles, sigma, 3);
      o.num_frames = F;
      const PlanarMotionSummary s = SolveScene(o);
      EXPECT_EQ(s.status, PlanarMotionStatus::kTrigIllConditioned) << sigma << " " << F << " " << s.message
                                                                   << " rms " << s.rms_px << " ratio " << s.trig_ratio;
      EXPECT_EQ(s.motion_rank, 5);  // the rank test alone would have passed it
    }
}

TEST(PlanarDegenerate, EveryCameraViewingAlongTheMotionPlane) {
  for (double sigma : {0.0, 0.5}) {
    PlanarSceneOptions o = Base(SceneMotion::kSpread, sigma, 4);
    o.elevation_deg = {0.0, 0.0, 0.0};
    const PlanarMotionSummary s = SolveScene(o);
    EXPECT_EQ(s.status, PlanarMotionStatus::kAllCamerasInMotionPlane) << sigma << " " << s.message;
  }
}

// No false alarms: generic (widely spread) scenes with noise are solved, with an RMS near the noise floor for spread motion.
TEST(PlanarDegenerate, GenericNoisyScenesAreOk) {
  // Smooth motion with noise is judged in planar_refinement_test (its closed form is a poor start, MATH C.1).
  for (auto motion : {SceneMotion::kSpread})
    for (double sigma : {0.5, 1.0, 2.0})
      for (uint32_t seed : {1u, 2u, 3u}) {
        const PlanarMotionSummary s = SolveScene(Base(motion, sigma, seed));
        EXPECT_EQ(s.status, PlanarMotionStatus::kOk) << static_cast<int>(motion) << " " << sigma << " " << s.message;
        EXPECT_EQ(s.motion_rank, 5);
        EXPECT_NEAR(s.noise_sigma_px, sigma, 0.15 * sigma);
        if (motion == SceneMotion::kSpread) {
          EXPECT_LT(s.rms_px, 1.3 * std::sqrt(2.0) * sigma);
        }
      }
}

}  // namespace
}  // namespace rigrecon::planar
