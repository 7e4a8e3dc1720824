// The analytic Jacobians of PlanarReprojectionCost against automatic differentiation of ProjectPlanarPoint (the same
// image, docs/math.md §D.3), for the three lens models, rotation increments from zero (the series) to 0.8 rad.
#include "planar/perspective_projection.h"

#include <random>

#include <Eigen/Geometry>
#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

namespace rigrecon::planar {
namespace {

struct AutoDiffReprojection {
  double u, v;
  const camera::CameraModel* intr;
  Eigen::Matrix3d R0;
  template <typename T>
  bool operator()(const T* pose, const T* dw, const T* C, const T* s, T* r) const {
    T uv[2];
    if (!ProjectPlanarPoint(pose[0], pose[1], pose[2], dw, C, s, R0, *intr, uv)) return false;
    r[0] = uv[0] - u;
    r[1] = uv[1] - v;
    return true;
  }
};

camera::CameraModel Lens(int which) {
  camera::CameraModel m;
  m.image_size = {640, 480};
  m.K = {400.0, 410.0, 321.0, 238.0};
  if (which == 1) m.distortion = {camera::DistortionModel::kRadTan, {-0.3, 0.09, 0.001, -0.0005, -0.01}};
  if (which == 2) m.distortion = {camera::DistortionModel::kEquidistant, {0.05, -0.01, 0.002, -0.0003}};
  return m;
}

TEST(PlanarReprojectionCost, MatchesAutomaticDifferentiation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int compared = 0;
  for (int lens = 0; lens < 3; ++lens) {
    const camera::CameraModel intr = Lens(lens);
    for (const double dw_scale : {0.0, 1e-7, 1e-5, 1e-3, 0.1, 0.8}) {
      for (int trial = 0; trial < 40; ++trial) {
        // A camera 2 m from the rig origin looking at it (R0: optical axis towards the origin), a point near it.
        const Eigen::Vector3d C(2.0 * std::cos(3.0 * U(rng)), 2.0 * std::sin(3.0 * U(rng)), 1.0 + 0.3 * U(rng));
        const Eigen::Vector3d z = (-C).normalized(), x = z.cross(Eigen::Vector3d::UnitZ()).normalized(), y = z.cross(x);
        Eigen::Matrix3d R0;
        R0.row(0) = x.transpose();
        R0.row(1) = y.transpose();
        R0.row(2) = z.transpose();
        double pose[3] = {3.0 * U(rng), 0.2 * U(rng), 0.2 * U(rng)};
        double dw[3] = {dw_scale * U(rng), dw_scale * U(rng), dw_scale * U(rng)};
        double c[3] = {C.x(), C.y(), C.z()};
        double s[3] = {0.15 * U(rng), 0.15 * U(rng), 0.15 * U(rng)};
        const double* params[4] = {pose, dw, c, s};
        const double u = 320 + 50 * U(rng), v = 240 + 50 * U(rng);
        PlanarReprojectionCost analytic(u, v, &intr, R0);
        ceres::AutoDiffCostFunction<AutoDiffReprojection, 2, 3, 3, 3, 3> automatic(
            new AutoDiffReprojection{u, v, &intr, R0});
        double ra[2], rb[2], Ja[4][6], Jb[4][6];
        double* ja[4] = {Ja[0], Ja[1], Ja[2], Ja[3]};
        double* jb[4] = {Jb[0], Jb[1], Jb[2], Jb[3]};
        const bool oka = analytic.Evaluate(params, ra, ja), okb = automatic.Evaluate(params, rb, jb);
        ASSERT_EQ(oka, okb);
        if (!oka) continue;
        double scale = 0.0;
        for (auto& b : Jb)
          for (double e : b) scale = std::max(scale, std::abs(e));
        for (int i = 0; i < 2; ++i) EXPECT_NEAR(ra[i], rb[i], 1e-9 * (1 + std::abs(rb[i])));
        for (int b = 0; b < 4; ++b)
          for (int e = 0; e < 6; ++e)
            EXPECT_NEAR(Ja[b][e], Jb[b][e], 1e-9 * scale) << "lens " << lens << " dw " << dw_scale << " block " << b;
        ++compared;
      }
    }
  }
  EXPECT_GE(compared, 600);  // nearly every trial is in front of the camera
}

// Behind the camera: no pixel, as the automatic version.
TEST(PlanarReprojectionCost, PointBehindTheCameraHasNoPixel) {
  const camera::CameraModel intr = Lens(1);
  PlanarReprojectionCost cost(0, 0, &intr, Eigen::Matrix3d::Identity());
  double pose[3] = {0, 0, 0}, dw[3] = {0, 0, 0}, c[3] = {0, 0, 1}, s[3] = {0, 0, 0};
  const double* params[4] = {pose, dw, c, s};
  double r[2];
  EXPECT_FALSE(cost.Evaluate(params, r, nullptr));
}

}  // namespace
}  // namespace rigrecon::planar
