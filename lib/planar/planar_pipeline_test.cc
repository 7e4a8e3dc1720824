// The window pipeline (planar_pipeline.h): the acceptance rule ("accept only at the noise floor"), the warm
// start, and the result's invariants (a solution only when OK; structural statuses are not hidden).
#include "planar/planar_pipeline.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/check.h"
#include "planar/planar_alignment.h"
#include "planar/planar_scene.h"

namespace rigrecon::planar {
namespace {

PlanarScene Scene(SceneMotion motion, double sigma, uint32_t seed = 5) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 8;
  o.num_frames = 60;
  o.motion = motion;
  o.noise_sigma_px = sigma;
  o.seed = seed;
  return MakePlanarScene(o);
}

TEST(PlanarPipeline, ClosedFormOnlyWithoutRefinement) {
  const PlanarScene scene = Scene(SceneMotion::kSpread, 0.0);
  const PlanarResult r = SolvePlanarWindow(scene.problem, {});
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_EQ(r.refined_from, PlanarRefinedFrom::kNotRefined);
  EXPECT_FALSE(r.refinement.has_value());
  EXPECT_EQ(r.rms_px, r.rms_closed_form_px);
  EXPECT_LT(r.rms_px, 1e-9);
  EXPECT_EQ(r.solution.num_frames(), 60);
  EXPECT_EQ(r.AmbiguityStrings(), std::vector<std::string>{"axis_translation_per_camera"});
  EXPECT_NE(r.BriefReport().find("OK"), std::string::npos);
}

TEST(PlanarPipeline, StructuralDegeneracyIsNeitherRefinedNorWarmStarted) {
  const PlanarScene scene = Scene(SceneMotion::kStraightLine, 0.3);
  PlanarPipelineOptions o;
  o.refine = true;
  o.initial = scene.truth;  // even a perfect warm start must not hide that the window determines nothing
  o.Check();
  const PlanarResult r = SolvePlanarWindow(scene.problem, o);
  EXPECT_EQ(r.status, PlanarMotionStatus::kStraightLineTranslation) << r.message;
  EXPECT_FALSE(r.refinement.has_value());
  EXPECT_TRUE(r.solution.cameras.empty());
  EXPECT_EQ(r.solution.num_frames(), 0);
}

TEST(PlanarPipeline, IllConditionedClosedFormIsAcceptedOnlyAtTheNoiseFloor) {
  const PlanarScene scene = Scene(SceneMotion::kSpread, 0.5);
  PlanarPipelineOptions o;
  o.refine = true;
  o.motion.max_rms_to_noise = 1.0;
  // The closed form's RMS c and the refined (maximum-likelihood) RMS m < c; a noise floor between them makes
  // the closed form "not determined at this noise level" while its refinement reaches the floor.
  const PlanarResult first = SolvePlanarWindow(scene.problem, o);
  ASSERT_TRUE(first.ok()) << first.BriefReport();
  const double c = first.rms_closed_form_px, m = first.rms_px;
  ASSERT_LT(m, 0.999 * c);
  o.motion.pixel_noise_sigma = 0.5 * (c + m) / std::sqrt(2.0);
  o.refine = false;
  const PlanarResult closed = SolvePlanarWindow(scene.problem, o);
  ASSERT_EQ(closed.status, PlanarMotionStatus::kTrigIllConditioned) << closed.message;
  EXPECT_TRUE(closed.closed_form.has_solution);
  EXPECT_TRUE(closed.solution.cameras.empty());  // a poor start is not published
  o.refine = true;
  const PlanarResult refined = SolvePlanarWindow(scene.problem, o);
  ASSERT_TRUE(refined.ok()) << refined.BriefReport();
  EXPECT_EQ(refined.refined_from, PlanarRefinedFrom::kClosedForm);
  EXPECT_NEAR(refined.rms_px, m, 1e-9);
  EXPECT_NEAR(refined.rms_closed_form_px, c, 1e-9);
  EXPECT_NE(refined.message.find("noise floor"), std::string::npos);
  EXPECT_NEAR(ReprojectionRms(scene.problem, refined.solution), refined.rms_px, 1e-9);
  // With a floor below the maximum-likelihood RMS it keeps the closed form's status and publishes nothing.
  o.motion.pixel_noise_sigma = 0.9 * m / std::sqrt(2.0);
  const PlanarResult strict = SolvePlanarWindow(scene.problem, o);
  EXPECT_EQ(strict.status, PlanarMotionStatus::kTrigIllConditioned);
  EXPECT_TRUE(strict.solution.cameras.empty());
  EXPECT_EQ(strict.rms_px, strict.rms_closed_form_px);
}

TEST(PlanarPipeline, WarmStartIsUsedAndComesOutInItsFrame) {
  const double sigma = 0.5;
  const PlanarScene scene = Scene(SceneMotion::kSpread, sigma);
  PlanarPipelineOptions o = RealTimePipelineOptions();
  o.initial = scene.truth;
  o.Check();
  const PlanarResult r = SolvePlanarWindow(scene.problem, o);
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  EXPECT_EQ(r.refined_from, PlanarRefinedFrom::kWarmStart);
  EXPECT_LE(r.rms_px, r.rms_closed_form_px);
  EXPECT_LE(r.rms_px, std::sqrt(2.0) * sigma * 1.05);
  // In the warm start's (the truth's) frame: no alignment needed.
  for (Eigen::Index f = 0; f < 60; ++f)
    EXPECT_NEAR(std::remainder(r.solution.angle[f] - scene.truth.angle[f], 2 * M_PI), 0.0, 0.02) << f;

  // A warm start without one of the window's cameras is not usable: the closed form is refined instead.
  PlanarMotionSolution partial = scene.truth;
  partial.cameras.erase(partial.cameras.begin());
  o.initial = partial;
  const PlanarResult fallback = SolvePlanarWindow(scene.problem, o);
  ASSERT_TRUE(fallback.ok()) << fallback.BriefReport();
  EXPECT_EQ(fallback.refined_from, PlanarRefinedFrom::kClosedForm);
}

TEST(PlanarPipeline, WarmStartTriangulatesPointsItLacks) {
  const PlanarScene scene = Scene(SceneMotion::kSpread, 0.0);
  PlanarMotionSolution initial = scene.truth;
  PlanarCameraSolution& cam = initial.cameras[1];
  const std::string missing = cam.point_ids[2];
  cam.point_ids.erase(cam.point_ids.begin() + 2);
  Eigen::Matrix3Xd kept(3, cam.points.cols() - 1);
  kept << cam.points.leftCols(2), cam.points.rightCols(cam.points.cols() - 3);
  cam.points = kept;
  PlanarMotionSolution warm;
  ASSERT_TRUE(WarmStartSolution(scene.problem, initial, &warm));
  EXPECT_LT((*warm.cameras[1].FindPoint(missing) - *scene.truth.cameras[1].FindPoint(missing)).norm(), 1e-9);
  EXPECT_LT(ReprojectionRms(scene.problem, warm), 1e-9);
  initial.utimes.pop_back();  // a frame without a pose
  EXPECT_FALSE(WarmStartSolution(scene.problem, initial, &warm));
}

TEST(PlanarPipeline, OptionsAreChecked) {
  PlanarPipelineOptions o;
  o.time_budget_ms = -1;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.refinement.max_iterations = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.motion.min_motion_snr = 0.5;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.initial = PlanarMotionSolution();
  o.initial->axis = Eigen::Vector3d::UnitX();
  EXPECT_THROW(o.Check(), InputError);
  EXPECT_NO_THROW(RealTimePipelineOptions().Check());
}

TEST(PlanarPipeline, FailedResultCarriesOnlyTheStatus) {
  const PlanarResult r = FailedPlanarResult(PlanarMotionStatus::kNoObservations, "nothing seen");
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(std::string(StatusName(r.status)), "NO_OBSERVATIONS");
  EXPECT_EQ(r.message, "nothing seen");
  EXPECT_TRUE(r.solution.cameras.empty());
}

}  // namespace
}  // namespace rigrecon::planar
