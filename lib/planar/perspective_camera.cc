#include "planar/perspective_camera.h"

#include <Eigen/LU>

#include <ceres/jet.h>

namespace rigrecon::planar {

std::string PerspectiveIntrinsics::Problem() const {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(K[i])) return "K is not finite";
  if (!(K[0] > 0.0 && K[1] > 0.0)) return "K: fx and fy must be > 0";
  for (double c : coeffs)
    if (!std::isfinite(c)) return "distortion coefficient is not finite";
  switch (model) {
    case LensDistortion::kNone:
      if (!coeffs.empty()) return "distortion coefficients given without a model";
      break;
    case LensDistortion::kRadtan:
      if (coeffs.size() != 4 && coeffs.size() != 5 && coeffs.size() != 8)
        return "radtan needs 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]])";
      break;
    case LensDistortion::kEquidistant:
      if (coeffs.size() != 4) return "equidistant needs 4 coefficients (k1 k2 k3 k4)";
      break;
  }
  return "";
}

bool UnprojectPixel(const PerspectiveIntrinsics& in, const Eigen::Vector2d& uv, Eigen::Vector2d* xy) {
  const Eigen::Vector2d target((uv.x() - in.K[2]) / in.K[0], (uv.y() - in.K[3]) / in.K[1]);
  if (in.model == LensDistortion::kNone) {
    *xy = target;
    return true;
  }
  // Newton on d(x) = target with the Jacobian by forward-mode differentiation (ceres::Jet).
  using Jet = ceres::Jet<double, 2>;
  Eigen::Vector2d x = target;
  for (int it = 0; it < 50; ++it) {
    Jet xd, yd;
    DistortNormalised(in, Jet(x.x(), 0), Jet(x.y(), 1), &xd, &yd);
    const Eigen::Vector2d r(xd.a - target.x(), yd.a - target.y());
    if (r.norm() < 1e-15 * (1.0 + target.norm())) {
      *xy = x;
      return true;
    }
    Eigen::Matrix2d J;
    J << xd.v[0], xd.v[1], yd.v[0], yd.v[1];
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12) || !std::isfinite(det)) return false;
    x -= J.inverse() * r;
    if (!x.allFinite()) return false;
  }
  Jet xd, yd;
  DistortNormalised(in, Jet(x.x(), 0), Jet(x.y(), 1), &xd, &yd);
  *xy = x;
  return Eigen::Vector2d(xd.a - target.x(), yd.a - target.y()).norm() < 1e-10 * (1.0 + target.norm());
}

}  // namespace rigrecon::planar
