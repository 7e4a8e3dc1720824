#include "camera/camera_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <ceres/jet.h>

namespace rigrecon::camera {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Unproject's valid region never goes beyond this angle from the optical axis (tan(89°) ≈ 57 normalised).
constexpr double kMaxValidAngle = 89.0 * kPi / 180.0;
constexpr double kConvergedResidual = 1e-14;  // normalised units (≈ 1e-11 px at f = 1000 px)
constexpr int kMaxNewtonIterations = 50;

bool AllFinite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// The radial map of the model along one direction, as a function of the undistorted radius r (radtan, tangential
// terms left out) or of the angle θ (equidistant): the distorted radius and its derivative.
struct RadialMap {
  const CameraModel* cam;
  bool angular;  // equidistant: variable θ, value θ_d (= distorted normalised radius)

  // Value and derivative at s (r or θ); `ok` false where a rational model's denominator is not positive.
  void Eval(double s, double* value, double* derivative, bool* ok) const {
    const std::vector<double>& k = cam->distortion.coeffs;
    *ok = true;
    if (angular) {
      const double t2 = s * s;
      *value = s * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      *derivative = 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])));
      return;
    }
    const double r2 = s * s;
    const int n = static_cast<int>(k.size());
    const double k3 = n >= 5 ? k[4] : 0.0;
    const double num = 1 + r2 * (k[0] + r2 * (k[1] + r2 * k3));
    const double dnum = 2 * s * (k[0] + r2 * (2 * k[1] + r2 * 3 * k3));
    double den = 1, dden = 0;
    if (n >= 8) {
      den = 1 + r2 * (k[5] + r2 * (k[6] + r2 * k[7]));
      dden = 2 * s * (k[5] + r2 * (2 * k[6] + r2 * 3 * k[7]));
    }
    if (!(den > 0)) {
      *ok = false;
      *value = *derivative = 0;
      return;
    }
    const double radial = num / den;
    const double dradial = (dnum * den - num * dden) / (den * den);
    *value = s * radial;
    *derivative = radial + s * dradial;
  }

  // Largest s in [0, s_limit] up to which the map is strictly increasing: a scan in angle, then bisection.
  double MaxMonotone(double s_limit) const {
    constexpr int kSteps = 256;
    double prev = 0;
    for (int i = 1; i <= kSteps; ++i) {
      const double angle = kMaxValidAngle * i / kSteps;
      const double s = std::min(s_limit, angular ? angle : std::tan(angle));
      double value, derivative;
      bool ok;
      Eval(s, &value, &derivative, &ok);
      if (!ok || !(derivative > 0)) {
        double lo = prev, hi = s;
        for (int b = 0; b < 60; ++b) {
          const double mid = 0.5 * (lo + hi);
          Eval(mid, &value, &derivative, &ok);
          (ok && derivative > 0 ? lo : hi) = mid;
        }
        return lo;
      }
      if (s >= s_limit) return s_limit;
      prev = s;
    }
    return prev;
  }

  // s in [0, s_max] with value(s) = target (value increasing there): Newton, safeguarded by bisection.
  // Returns false when target is beyond value(s_max).
  bool Invert(double target, double s_max, double* s_out) const {
    double v_max, d, lo = 0, hi = s_max;
    bool ok;
    Eval(s_max, &v_max, &d, &ok);
    if (!(target <= v_max)) return false;
    double s = std::min(target, s_max);
    for (int i = 0; i < 100; ++i) {
      double value;
      Eval(s, &value, &d, &ok);
      const double f = value - target;
      if (f > 0) hi = s; else lo = s;
      if (std::abs(f) <= kConvergedResidual * std::max(1.0, target)) break;
      double next = d > 0 ? s - f / d : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (hi - lo < 1e-300) break;
      s = next;
    }
    *s_out = s;
    return true;
  }
};

}  // namespace

const char* DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone: return "none";
    case DistortionModel::kRadTan: return "radtan";
    case DistortionModel::kEquidistant: return "equidistant";
  }
  return "?";
}

bool ParseDistortionModel(const std::string& name, DistortionModel* model) {
  for (DistortionModel m : {DistortionModel::kNone, DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    if (name == DistortionModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

const char* UnprojectStatusName(UnprojectStatus status) {
  switch (status) {
    case UnprojectStatus::kOk: return "OK";
    case UnprojectStatus::kOutsideValidRegion: return "OUTSIDE_VALID_REGION";
    case UnprojectStatus::kNotConverged: return "NOT_CONVERGED";
    case UnprojectStatus::kNonFinite: return "NON_FINITE";
  }
  return "?";
}

std::string CameraModel::Validate() const {
  if (image_size[0] < 0 || image_size[1] < 0) return "image_size: width and height must not be negative";
  if (!(std::isfinite(K[0]) && K[0] > 0) || !(std::isfinite(K[1]) && K[1] > 0)) {
    return "K: fx and fy must be positive and finite";
  }
  if (!std::isfinite(K[2]) || !std::isfinite(K[3])) return "K: cx and cy must be finite";
  const int n = static_cast<int>(distortion.coeffs.size());
  if (!IsValidCoeffCount(distortion.model, n)) {
    const char* counts = distortion.model == DistortionModel::kRadTan ? "4, 5 or 8"
                         : distortion.model == DistortionModel::kEquidistant ? "4" : "0";
    return std::string("distortion: ") + DistortionModelName(distortion.model) + " takes " + counts +
           " coefficients, not " + std::to_string(n);
  }
  if (!AllFinite(distortion.coeffs)) return "distortion: coefficients must be finite";
  if (HasDistortion() && !(MaxValidRadius() > 0.05)) {
    return "distortion: the model folds back within 3° of the optical axis (coefficients implausible)";
  }
  return "";
}

Eigen::Vector2d CameraModel::Distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* J) const {
  const int n = static_cast<int>(distortion.coeffs.size());
  if (J == nullptr) {
    const double in[2] = {xy[0], xy[1]};
    double out[2];
    camera::Distort(distortion.model, distortion.coeffs.data(), n, in, out);
    return {out[0], out[1]};
  }
  using Jet = ceres::Jet<double, 2>;
  const Jet in[2] = {Jet(xy[0], 0), Jet(xy[1], 1)};
  Jet out[2];
  camera::Distort(distortion.model, distortion.coeffs.data(), n, in, out);
  J->row(0) = out[0].v.transpose();
  J->row(1) = out[1].v.transpose();
  return {out[0].a, out[1].a};
}

Eigen::Vector2d CameraModel::ProjectNormalised(const Eigen::Vector2d& xy, Eigen::Matrix2d* J) const {
  const Eigen::Vector2d xy_d = Distort(xy, J);
  if (J != nullptr) {
    J->row(0) *= K[0];
    J->row(1) *= K[1];
  }
  return {K[0] * xy_d[0] + K[2], K[1] * xy_d[1] + K[3]};
}

Eigen::Vector2d CameraModel::Project(const Eigen::Vector3d& X_c, Eigen::Matrix<double, 2, 3>* J) const {
  const double iz = 1.0 / X_c[2];
  const Eigen::Vector2d xy(X_c[0] * iz, X_c[1] * iz);
  if (J == nullptr) return ProjectNormalised(xy);
  Eigen::Matrix2d J_uv_xy;
  const Eigen::Vector2d uv = ProjectNormalised(xy, &J_uv_xy);
  Eigen::Matrix<double, 2, 3> J_xy_X;
  J_xy_X << iz, 0, -xy[0] * iz, 0, iz, -xy[1] * iz;
  *J = J_uv_xy * J_xy_X;
  return uv;
}

double CameraModel::MaxValidRadius() const { return Undistorter(*this).max_valid_radius(); }

Undistorter::Undistorter(const CameraModel& model) : model_(model) {
  switch (model_.distortion.model) {
    case DistortionModel::kNone:
      r_max_ = std::numeric_limits<double>::infinity();
      s_max_ = r_max_;
      break;
    case DistortionModel::kRadTan:
      s_max_ = RadialMap{&model_, false}.MaxMonotone(std::tan(kMaxValidAngle));
      r_max_ = s_max_;
      break;
    case DistortionModel::kEquidistant:
      s_max_ = RadialMap{&model_, true}.MaxMonotone(kMaxValidAngle);
      r_max_ = std::tan(s_max_);
      break;
  }
}

UnprojectResult Undistorter::Undistort(const Eigen::Vector2d& xy_d, Eigen::Matrix2d* J) const {
  const CameraModel& cam = model_;
  UnprojectResult result;
  if (!xy_d.allFinite()) {
    result.status = UnprojectStatus::kNonFinite;
    return result;
  }
  if (!cam.HasDistortion()) {
    result.status = UnprojectStatus::kOk;
    result.xy = xy_d;
    if (J != nullptr) J->setIdentity();
    return result;
  }
  const double r_d = xy_d.norm();
  const bool angular = cam.distortion.model == DistortionModel::kEquidistant;
  const RadialMap radial{&cam, angular};
  const double s_max = s_max_;
  const double r_max = r_max_;

  // Start: the inverse of the radial part along xy_d's direction (exact for equidistant and for radtan without
  // tangential terms), clamped to the valid region.
  double s = 0;
  bool inside = radial.Invert(r_d, s_max, &s);
  if (!inside) s = s_max;
  const double r0 = angular ? std::tan(s) : s;
  Eigen::Vector2d xy = r_d > 0 ? Eigen::Vector2d(xy_d * (r0 / r_d)) : Eigen::Vector2d::Zero();

  // Newton on distort(xy) = xy_d (the tangential terms), halving steps that do not reduce the residual.
  Eigen::Matrix2d Jd;
  Eigen::Vector2d f = cam.Distort(xy, &Jd) - xy_d;
  double res = f.norm();
  int it = 0;
  const double tol = kConvergedResidual * std::max(1.0, r_d);
  while (res > tol && it < kMaxNewtonIterations) {
    ++it;
    const double det = Jd.determinant();
    if (!(std::abs(det) > 1e-300)) break;
    const Eigen::Vector2d step = Jd.inverse() * f;
    double lambda = 1;
    bool improved = false;
    for (int h = 0; h < 30; ++h, lambda *= 0.5) {
      const Eigen::Vector2d cand = xy - lambda * step;
      Eigen::Matrix2d Jc;
      const Eigen::Vector2d fc = cam.Distort(cand, &Jc) - xy_d;
      if (fc.allFinite() && fc.norm() < res) {
        xy = cand;
        f = fc;
        Jd = Jc;
        res = fc.norm();
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  result.xy = xy;
  result.iterations = it;
  result.residual = res;
  if (!(res <= tol)) {
    result.status = inside ? UnprojectStatus::kNotConverged : UnprojectStatus::kOutsideValidRegion;
    return result;
  }
  if (xy.norm() > r_max * (1 + 1e-12) || !(Jd.determinant() > 0)) {
    result.status = UnprojectStatus::kOutsideValidRegion;
    return result;
  }
  result.status = UnprojectStatus::kOk;
  if (J != nullptr) *J = Jd.inverse();
  return result;
}

UnprojectResult Undistorter::Unproject(const Eigen::Vector2d& uv, Eigen::Matrix2d* J_xy_uv) const {
  const std::array<double, 4>& K = model_.K;
  const Eigen::Vector2d xy_d((uv[0] - K[2]) / K[0], (uv[1] - K[3]) / K[1]);
  UnprojectResult result = Undistort(xy_d, J_xy_uv);
  if (result.ok() && J_xy_uv != nullptr) {
    J_xy_uv->col(0) /= K[0];
    J_xy_uv->col(1) /= K[1];
  }
  return result;
}

UnprojectResult CameraModel::Undistort(const Eigen::Vector2d& xy_d, Eigen::Matrix2d* J) const {
  return Undistorter(*this).Undistort(xy_d, J);
}

UnprojectResult CameraModel::Unproject(const Eigen::Vector2d& uv, Eigen::Matrix2d* J_xy_uv) const {
  return Undistorter(*this).Unproject(uv, J_xy_uv);
}

}  // namespace rigrecon::camera
