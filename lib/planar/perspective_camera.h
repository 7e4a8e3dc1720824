// Intrinsics of one camera for the perspective planar solver: pinhole K with OpenCV's radtan or equidistant
// (cv::fisheye) distortion of normalised coordinates, templated so that Ceres' automatic differentiation can run
// through it (docs/math.md §D.1). Pixel convention: u = fx x_d + cx, v = fy y_d + cy (K used exactly as written).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigrecon::planar {

enum class LensDistortion { kNone, kRadtan, kEquidistant };

struct PerspectiveIntrinsics {
  Eigen::Vector4d K = Eigen::Vector4d(1, 1, 0, 0);  // fx, fy, cx, cy (px)
  LensDistortion model = LensDistortion::kNone;
  std::vector<double> coeffs;  // radtan: k1 k2 p1 p2 [k3 [k4 k5 k6]]; equidistant: k1 k2 k3 k4

  // Empty when valid, else what is wrong.
  std::string Problem() const;
};

// Distorted normalised coordinates (xd, yd) of the normalised pinhole point (x, y) = X_c[0:2] / X_c[2].
template <typename T>
void DistortNormalised(const PerspectiveIntrinsics& in, const T& x, const T& y, T* xd, T* yd) {
  const auto c = [&](std::size_t i) { return i < in.coeffs.size() ? in.coeffs[i] : 0.0; };
  switch (in.model) {
    case LensDistortion::kNone:
      *xd = x;
      *yd = y;
      return;
    case LensDistortion::kRadtan: {
      const T r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
      const T radial = (1.0 + c(0) * r2 + c(1) * r4 + c(4) * r6) / (1.0 + c(5) * r2 + c(6) * r4 + c(7) * r6);
      *xd = x * radial + 2.0 * c(2) * x * y + c(3) * (r2 + 2.0 * x * x);
      *yd = y * radial + c(2) * (r2 + 2.0 * y * y) + 2.0 * c(3) * x * y;
      return;
    }
    case LensDistortion::kEquidistant: {
      using std::atan;
      using std::sqrt;
      const T r2 = x * x + y * y;
      if (!(r2 > 1e-30)) {  // the centre: theta_d / r -> 1
        *xd = x;
        *yd = y;
        return;
      }
      const T r = sqrt(r2);
      const T th = atan(r), th2 = th * th;
      const T thd = th * (1.0 + th2 * (c(0) + th2 * (c(1) + th2 * (c(2) + th2 * c(3)))));
      *xd = x * (thd / r);
      *yd = y * (thd / r);
      return;
    }
  }
}

// Pixel of the camera-frame point Xc (Xc[2] > 0 assumed by the caller).
template <typename T>
void ProjectCameraPoint(const PerspectiveIntrinsics& in, const T* Xc, T* uv) {
  const T x = Xc[0] / Xc[2], y = Xc[1] / Xc[2];
  T xd = T(0.0), yd = T(0.0);
  DistortNormalised(in, x, y, &xd, &yd);
  uv[0] = in.K[0] * xd + in.K[2];
  uv[1] = in.K[1] * yd + in.K[3];
}

// Inverse of the projection up to depth: normalised pinhole coordinates (x, y) of pixel `uv` (Newton's method on
// the distortion, started from the distorted point). Returns false when it does not converge (outside the
// invertible part of the lens model).
bool UnprojectPixel(const PerspectiveIntrinsics& in, const Eigen::Vector2d& uv, Eigen::Vector2d* xy);

}  // namespace rigrecon::planar
