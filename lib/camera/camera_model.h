// CameraModel: one camera's intrinsics — image size, pinhole K = (fx, fy, cx, cy) in rigrecon's pixel
// convention (docs/formats.md: the top-left pixel's centre is (0.5, 0.5); u = fx x_d + cx, no skew, no
// half-pixel shift) and a lens distortion model (distortion.h). Project, unproject (undistort) and their
// Jacobians; docs/formats.md "Camera model".
//
// Templates (ProjectToPixel, NormalisedToPixel) serve Ceres autodiff cost functors with fixed intrinsics:
//   T X_c[3] = ...;  T uv[2];  camera::ProjectToPixel(model, X_c, uv);
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/distortion.h"

namespace rigrecon::camera {

struct Distortion {
  DistortionModel model = DistortionModel::kNone;
  std::vector<double> coeffs;  // OpenCV's order (distortion.h); size: IsValidCoeffCount(model, size)

  bool operator==(const Distortion&) const = default;
};

// Why an Unproject failed (or not).
enum class UnprojectStatus {
  kOk,
  kOutsideValidRegion,  // the pixel lies outside the image of the region where the model is invertible
  kNotConverged,        // the iteration did not converge (should not happen inside the valid region)
  kNonFinite,           // NaN / inf input
};
const char* UnprojectStatusName(UnprojectStatus status);

struct UnprojectResult {
  UnprojectStatus status = UnprojectStatus::kNotConverged;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // normalised undistorted coordinates (X/Z, Y/Z)
  int iterations = 0;
  double residual = 0;  // |distort(xy) - xy_d| at the answer, normalised units

  bool ok() const { return status == UnprojectStatus::kOk; }
};

struct CameraModel {
  std::array<int, 2> image_size{0, 0};  // width, height (px); 0 = unknown
  std::array<double, 4> K{1.0, 1.0, 0.0, 0.0};  // fx, fy, cx, cy (px, rigrecon's convention)
  Distortion distortion;

  bool operator==(const CameraModel&) const = default;

  // "" when valid, otherwise what is wrong ("K: fx must be positive and finite", "distortion: radtan takes 4,
  // 5 or 8 coefficients, not 6", ...). Callers at the boundary turn it into InputError naming the file.
  std::string Validate() const;
  bool HasDistortion() const { return distortion.model != DistortionModel::kNone; }

  // Pixel of a point in the camera frame (X_c[2] > 0). J (optional): d(u, v) / d(X_c), 2×3.
  Eigen::Vector2d Project(const Eigen::Vector3d& X_c, Eigen::Matrix<double, 2, 3>* J = nullptr) const;
  // Pixel of normalised undistorted coordinates. J (optional): d(u, v) / d(x, y), 2×2.
  Eigen::Vector2d ProjectNormalised(const Eigen::Vector2d& xy, Eigen::Matrix2d* J = nullptr) const;
  // Distorted normalised coordinates (no K). J (optional): d(x_d, y_d) / d(x, y).
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy, Eigen::Matrix2d* J = nullptr) const;

  // Normalised undistorted coordinates of a pixel: Newton's method on distort(xy) = K⁻¹ uv, started at the
  // distorted point, with step halving, converged when the residual is below 1e-14 (normalised units, i.e.
  // ~1e-11 px). J_xy_uv (optional, set when ok): d(x, y) / d(u, v), 2×2 (the inverse of ProjectNormalised's
  // Jacobian at the answer), for covariance propagation: Σ_xy = J Σ_uv Jᵀ.
  UnprojectResult Unproject(const Eigen::Vector2d& uv, Eigen::Matrix2d* J_xy_uv = nullptr) const;
  // The same on distorted normalised coordinates (x_d = (u - cx) / fx, ...). J: d(x, y) / d(x_d, y_d).
  UnprojectResult Undistort(const Eigen::Vector2d& xy_d, Eigen::Matrix2d* J = nullptr) const;

  // Radius |xy| of normalised undistorted coordinates up to which the model's radial part is strictly
  // increasing (so invertible): infinity for none; otherwise at most tan(89°) (rays within 89° of the optical
  // axis). Unproject reports kOutsideValidRegion for pixels whose answer lies beyond.
  double MaxValidRadius() const;
};

// Unprojection of many pixels of one camera: CameraModel::Unproject with the valid region computed once
// (CameraModel::Unproject computes it per call, a few hundred evaluations of the radial map). Holds a copy.
class Undistorter {
 public:
  explicit Undistorter(const CameraModel& model);
  UnprojectResult Unproject(const Eigen::Vector2d& uv, Eigen::Matrix2d* J_xy_uv = nullptr) const;
  UnprojectResult Undistort(const Eigen::Vector2d& xy_d, Eigen::Matrix2d* J = nullptr) const;
  const CameraModel& model() const { return model_; }
  double max_valid_radius() const { return r_max_; }

 private:
  CameraModel model_;
  double s_max_ = 0;  // valid limit of the radial map's variable (radius, or angle for equidistant)
  double r_max_ = 0;  // MaxValidRadius()
};

// Templates for autodiff: pixel of normalised undistorted coordinates / of a camera-frame point, with the
// model's (fixed, double) coefficients.
template <typename T>
void NormalisedToPixel(const CameraModel& cam, const T xy[2], T uv[2]) {
  T xy_d[2] = {T(0.0), T(0.0)};  // initialised: GCC 12 -O3 -Wmaybe-uninitialized through Distort's switch
  Distort(cam.distortion.model, cam.distortion.coeffs.data(), static_cast<int>(cam.distortion.coeffs.size()),
          xy, xy_d);
  uv[0] = T(cam.K[0]) * xy_d[0] + T(cam.K[2]);
  uv[1] = T(cam.K[1]) * xy_d[1] + T(cam.K[3]);
}

template <typename T>
void ProjectToPixel(const CameraModel& cam, const T X_c[3], T uv[2]) {
  const T xy[2] = {X_c[0] / X_c[2], X_c[1] / X_c[2]};
  NormalisedToPixel(cam, xy, uv);
}

}  // namespace rigrecon::camera
