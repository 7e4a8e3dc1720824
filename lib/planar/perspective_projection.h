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

}  // namespace rigrecon::planar
