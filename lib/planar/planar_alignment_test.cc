// Continuity across sliding windows: AlignToReference maps a new window's solution into the gauge of a previous
// one (the service's accumulated rig estimate) from the shared static cameras and point ids (docs/math.md §A.9).
#include <map>

#include <gtest/gtest.h>

#include "planar/planar_alignment.h"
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

std::map<std::string, PlanarCameraSolution> Cameras(const PlanarMotionSolution& s) {
  std::map<std::string, PlanarCameraSolution> out;
  for (const auto& c : s.cameras) out[c.id] = c;
  return out;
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
    const PlanarAlignment al = AlignToReference(b, Cameras(a));
    ASSERT_TRUE(al.ok) << al.message;
    EXPECT_EQ(al.common_cameras, 3);
    EXPECT_EQ(al.common_points, 24);
    if (sigma == 0.0) {
      EXPECT_LT(al.camera_rel_error, 1e-9);
    }
    ApplyGauge(al.gauge, &b);
    ExpectContinuous(a, b, sigma == 0.0 ? 1e-9 : 0.05);
    // The aligned window still reproduces its images.
    EXPECT_NEAR(ReprojectionRms(Window(scene.problem, 40, 60), b), sb.rms_px, 1e-9);
  }
}

TEST(PlanarAlign, AnyImagePreservingGaugeIsUndoneExactly) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 6;
  const PlanarScene scene = MakePlanarScene(o);
  PlanarMotionSolution a;
  PlanarMotionSummary s;
  ASSERT_TRUE(SolvePlanarMotion(scene.problem, {}, &a, &s)) << s.message;
  for (int eps : {1, -1}) {
    PlanarGauge g;  // A.9: a world similarity with the sense of rotation eps, object shift, per-camera axis shifts
    g.eps = eps;
    g.phi = 0.7;
    g.A_S = 1.3 * PlanarRotation(0.4) * Eigen::Vector2d(1.0, eps).asDiagonal();
    g.d_S = Eigen::Vector2d(0.1, -0.2);
    g.d_P = Eigen::Vector2d(2.0, 1.0);
    g.eps_k = {1, 1, 1};
    g.beta_k = {0.1, -0.2, 0.3};
    PlanarMotionSolution b = a;
    ApplyGauge(g, &b);
    EXPECT_LT(ReprojectionRms(scene.problem, b), 1e-9);  // the images do not see the gauge
    const PlanarAlignment al = AlignToReference(b, Cameras(a));
    ASSERT_TRUE(al.ok) << al.message;
    EXPECT_EQ(al.gauge.eps, eps);
    EXPECT_NEAR(al.gauge.Scale(), 1.0 / 1.3, 1e-12);
    ApplyGauge(al.gauge, &b);
    ExpectContinuous(a, b, 1e-9);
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
  PlanarAlignment al = AlignToReference(b, Cameras(a));
  EXPECT_FALSE(al.ok);
  EXPECT_EQ(al.common_cameras, 0);
  EXPECT_FALSE(al.message.empty());
  b = a;
  for (auto& c : b.cameras)
    for (auto& id : c.point_ids) id += "x";
  al = AlignToReference(b, Cameras(a));
  EXPECT_FALSE(al.ok);
  EXPECT_EQ(al.common_points, 0);
}

}  // namespace
}  // namespace rigrecon::planar
