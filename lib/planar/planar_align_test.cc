// Continuity across sliding windows: AlignToPrevious maps a new window's solution into the previous window's
// gauge from the shared static cameras and point ids (MATH A.9).
#include <map>

#include <gtest/gtest.h>

#include "planar/planar_eval.h"
#include "planar/planar_scene.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {
namespace {

PlanarMotionProblem Window(const PlanarMotionProblem& p, int first, int count) {
  PlanarMotionProblem w;
  w.utimes.assign(p.utimes.begin() + first, p.utimes.begin() + first + count);
  for (const auto& c : p.cameras) {
    PlanarCameraObservations wc = c;
    wc.W = c.W.middleRows(first, count);
    w.cameras.push_back(wc);
  }
  return w;
}

void ExpectContinuous(const PlanarMotionSolution& a, const PlanarMotionSolution& b, double tol) {
  std::map<int64_t, int> fa;
  for (std::size_t f = 0; f < a.utimes.size(); ++f) fa[a.utimes[f]] = static_cast<int>(f);
  int common = 0;
  for (std::size_t f = 0; f < b.utimes.size(); ++f) {
    const auto it = fa.find(b.utimes[f]);
    if (it == fa.end()) continue;
    ++common;
    EXPECT_NEAR(std::remainder(b.angle[static_cast<Eigen::Index>(f)] - a.angle[it->second], 2 * M_PI), 0.0, tol);
    EXPECT_LE((b.t.col(static_cast<Eigen::Index>(f)) - a.t.col(it->second)).norm(), tol * a.t.norm());
  }
  EXPECT_GT(common, 0);
  for (std::size_t k = 0; k < a.cameras.size(); ++k) {
    EXPECT_LE((b.cameras[k].P - a.cameras[k].P).norm(), tol * a.cameras[k].P.norm());
    EXPECT_LE((b.cameras[k].points - a.cameras[k].points).norm(), tol * (1.0 + a.cameras[k].points.norm()));
  }
}

TEST(PlanarAlign, SlidingWindowsShareOneRigFrame) {
  for (double sigma : {0.0, 0.3}) {
    PlanarSceneOptions o;
    o.num_cameras = 3;
    o.num_points_per_camera = 8;
    o.num_frames = 120;
    o.noise_sigma_px = sigma;
    const PlanarScene scene = MakePlanarScene(o);
    PlanarMotionSolution a, b;
    PlanarMotionSummary sa, sb;
    ASSERT_TRUE(SolvePlanarMotion(Window(scene.problem, 0, 60), {}, &a, &sa)) << sa.message;
    ASSERT_TRUE(SolvePlanarMotion(Window(scene.problem, 40, 60), {}, &b, &sb)) << sb.message;
    // Before alignment the windows disagree (each has its own gauge: alpha = 0 and t = 0 at its first frame).
    EXPECT_GT(std::abs(std::remainder(b.angle[0] - a.angle[40], 2 * M_PI)), 1e-3);
    std::string message;
    PlanarGauge g;
    ASSERT_TRUE(AlignToPrevious(a, &b, &message, &g)) << message;
    ExpectContinuous(a, b, sigma == 0.0 ? 1e-9 : 0.05);
    // The aligned window still reproduces its images.
    EXPECT_NEAR(ReprojectionRms(Window(scene.problem, 40, 60), b), sb.rms_px, 1e-9);
  }
}

TEST(PlanarAlign, RefusesWithoutSharedCamerasOrPoints) {
  PlanarSceneOptions o;
  o.num_cameras = 2;
  o.num_points_per_camera = 5;
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionSolution a, b;
  PlanarMotionSummary s;
  ASSERT_TRUE(SolvePlanarMotion(scene.problem, {}, &a, &s));
  b = a;
  for (auto& c : b.cameras) c.id += "_other";
  std::string message;
  const PlanarMotionSolution before = b;
  EXPECT_FALSE(AlignToPrevious(a, &b, &message));
  EXPECT_FALSE(message.empty());
  EXPECT_EQ(b.angle, before.angle);
  b = a;
  for (auto& c : b.cameras)
    for (auto& id : c.point_ids) id += "x";
  EXPECT_FALSE(AlignToPrevious(a, &b, &message));
}

}  // namespace
}  // namespace rigrecon::planar
