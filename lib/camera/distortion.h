// Lens distortion models as header templates: usable with double and with ceres::Jet (autodiff), no Ceres
// dependency here. docs/formats.md "Camera model".
//
// All functions map *normalised* image coordinates xy = (X_c[0] / X_c[2], X_c[1] / X_c[2]) of a point X_c in
// the camera's optical frame (x right, y down, z forward) to distorted normalised coordinates xy_d; pixels are
// then u = fx * xy_d[0] + cx, v = fy * xy_d[1] + cy (rigrecon's pixel convention, docs/formats.md).
//
// Models (coefficient order exactly as OpenCV's):
//   kNone         0 coefficients: xy_d = xy.
//   kRadTan       OpenCV's cv::projectPoints model, 4, 5 or 8 coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6]]):
//                   r2 = x² + y²,  radial = (1 + k1 r2 + k2 r2² + k3 r2³) / (1 + k4 r2 + k5 r2² + k6 r2³)
//                   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x²)
//                   y_d = y radial + p1 (r2 + 2 y²) + 2 p2 x y
//                 (missing trailing coefficients are zero; 8 = OpenCV's CALIB_RATIONAL_MODEL).
//   kEquidistant  cv::fisheye / Kalibr "pinhole-equi", 4 coefficients (k1, k2, k3, k4):
//                   r = |xy|, θ = atan(r), θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), xy_d = (θ_d / r) xy.
#pragma once

#include <cmath>
#include <string>

namespace rigrecon::camera {

enum class DistortionModel { kNone, kRadTan, kEquidistant };

// "none", "radtan", "equidistant" (the names of docs/formats.md).
const char* DistortionModelName(DistortionModel model);
// Inverse of DistortionModelName; returns false for an unknown name.
bool ParseDistortionModel(const std::string& name, DistortionModel* model);

// Whether `n` coefficients are a valid parameter count for `model` (none: 0; radtan: 4, 5, 8; equidistant: 4).
constexpr bool IsValidCoeffCount(DistortionModel model, int n) {
  switch (model) {
    case DistortionModel::kNone: return n == 0;
    case DistortionModel::kRadTan: return n == 4 || n == 5 || n == 8;
    case DistortionModel::kEquidistant: return n == 4;
  }
  return false;
}

// Below this radius |xy| the equidistant model uses its Taylor expansion θ_d / r = 1 + (k1 - 1/3) r² + O(r⁴)
// (exact to double precision there, and differentiable at r = 0 for autodiff, where sqrt is not).
inline constexpr double kEquidistantSmallRadius = 1e-6;

// OpenCV's radial-tangential (+ rational) model. `coeffs` has `n` entries, n in {4, 5, 8}. T: the type of the
// coordinates (double or a Jet); C: the type of the coefficients (double when they are fixed, T when optimised).
template <typename T, typename C>
void DistortRadTan(const C* coeffs, int n, const T xy[2], T xy_d[2]) {
  const T x = xy[0];
  const T y = xy[1];
  const T k1 = T(coeffs[0]), k2 = T(coeffs[1]), p1 = T(coeffs[2]), p2 = T(coeffs[3]);
  const T r2 = x * x + y * y;
  const T r4 = r2 * r2;
  const T r6 = r4 * r2;
  T numerator = T(1.0) + k1 * r2 + k2 * r4;
  if (n >= 5) numerator += T(coeffs[4]) * r6;
  T radial = numerator;
  if (n >= 8) {
    radial = numerator / (T(1.0) + T(coeffs[5]) * r2 + T(coeffs[6]) * r4 + T(coeffs[7]) * r6);
  }
  const T a1 = T(2.0) * x * y;
  xy_d[0] = x * radial + p1 * a1 + p2 * (r2 + T(2.0) * x * x);
  xy_d[1] = y * radial + p1 * (r2 + T(2.0) * y * y) + p2 * a1;
}

// cv::fisheye's equidistant model, 4 coefficients.
template <typename T, typename C>
void DistortEquidistant(const C* coeffs, const T xy[2], T xy_d[2]) {
  using std::atan;
  using std::sqrt;
  const T k1 = T(coeffs[0]), k2 = T(coeffs[1]), k3 = T(coeffs[2]), k4 = T(coeffs[3]);
  const T r2 = xy[0] * xy[0] + xy[1] * xy[1];
  T scale;  // θ_d / r
  if (r2 < T(kEquidistantSmallRadius * kEquidistantSmallRadius)) {
    scale = T(1.0) + (k1 - T(1.0 / 3.0)) * r2;
  } else {
    const T r = sqrt(r2);
    const T theta = atan(r);
    const T t2 = theta * theta;
    const T t4 = t2 * t2;
    const T t6 = t4 * t2;
    const T t8 = t4 * t4;
    scale = theta * (T(1.0) + k1 * t2 + k2 * t4 + k3 * t6 + k4 * t8) / r;
  }
  xy_d[0] = xy[0] * scale;
  xy_d[1] = xy[1] * scale;
}

// Dispatch on the model. `n` = number of coefficients (IsValidCoeffCount(model, n) must hold; not checked here:
// CameraModel::Validate checks it once at the boundary).
template <typename T, typename C>
void Distort(DistortionModel model, const C* coeffs, int n, const T xy[2], T xy_d[2]) {
  switch (model) {
    case DistortionModel::kNone:
      xy_d[0] = xy[0];
      xy_d[1] = xy[1];
      return;
    case DistortionModel::kRadTan:
      DistortRadTan(coeffs, n, xy, xy_d);
      return;
    case DistortionModel::kEquidistant:
      DistortEquidistant(coeffs, xy, xy_d);
      return;
  }
}

}  // namespace rigrecon::camera
