// The image of an object point under planar motion through a perspective camera (docs/math.md §D.1), templated
// for Ceres automatic differentiation; shared by the perspective bundle adjustment (perspective_solver.cc) and the
// clock-offset adjustment (lib/timesync/perspective_offsets.cc):
//   X = R(e3, al) s + (t1, t2, 0);  X_c = R0 Exp(dw) (X - C);  uv = K distort(X_c[0:2] / X_c[2]).
// dw: rotation increment (angle-axis, rig coordinates) right of the camera's reference rotation R0; C: its centre
// in the rig frame; s: the point in the object frame. False (no pixel) when the point is not in front (X_c[2] <= 0).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

#include "camera/camera_model.h"

namespace rigrecon::planar {

template <typename T>
bool ProjectPlanarPoint(const T& al, const T& t1, const T& t2, const T* dw, const T* C, const T* s,
                        const Eigen::Matrix3d& R0, const camera::CameraModel& intr, T uv[2]) {
  using std::cos;
  using std::sin;
  const T c = cos(al), sn = sin(al);
  const T Xr[3] = {c * s[0] - sn * s[1] + t1 - C[0], sn * s[0] + c * s[1] + t2 - C[1], s[2] - C[2]};
  T y[3];
  ceres::AngleAxisRotatePoint(dw, Xr, y);
  T Xc[3];
  for (int i = 0; i < 3; ++i) Xc[i] = R0(i, 0) * y[0] + R0(i, 1) * y[1] + R0(i, 2) * y[2];
  if (!(Xc[2] > T(0.0))) return false;
  camera::ProjectToPixel(intr, Xc, uv);
  return true;
}

// The same image with analytic Jacobians, for the window bundle adjustment (the real-time path: automatic
// differentiation through the lens model with 12 parameters per residual cost ~26 ms per LM iteration on a 4 x 20
// point, F = 60 window, bench/RESULTS.md). Parameter blocks (pose = (al, t1, t2), dw, C, s), shapes 3 each;
// residual uv - (u, v), 2. Chain (docs/math.md §D.3):
//   dX/dal = (-sin al s0 - cos al s1, cos al s0 - sin al s1, 0), dX/dt = [e1 e2], dX/ds = Rz(al), dX/dC = -I (via Xr);
//   y = Exp(dw) Xr, dy/dXr = Exp(dw), dy/ddw = -[y]x J_l(dw) (J_l: SO(3)'s left Jacobian,
//   I + (1 - cos th)/th^2 [w]x + (th - sin th)/th^3 [w]x^2);
//   X_c = R0 y; d(uv)/dX_c from camera::CameraModel::Project.
// Returns false (no pixel) when the point is not in front (X_c[2] <= 0), as ProjectPlanarPoint.
class PlanarReprojectionCost final : public ceres::SizedCostFunction<2, 3, 3, 3, 3> {
 public:
  PlanarReprojectionCost(double u, double v, const camera::CameraModel* intr, const Eigen::Matrix3d& R0)
      : u_(u), v_(v), intr_(intr), R0_(R0) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double u_, v_;
  const camera::CameraModel* intr_;
  Eigen::Matrix3d R0_;
};

}  // namespace rigrecon::planar
