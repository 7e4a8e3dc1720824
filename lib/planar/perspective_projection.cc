#include "planar/perspective_projection.h"

#include <cmath>

#include <Eigen/Geometry>

namespace rigrecon::planar {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

bool PlanarReprojectionCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* pose = parameters[0];
  const Eigen::Map<const Eigen::Vector3d> w(parameters[1]), C(parameters[2]), s(parameters[3]);
  const double c = std::cos(pose[0]), sn = std::sin(pose[0]);
  const Eigen::Vector3d X(c * s[0] - sn * s[1] + pose[1], sn * s[0] + c * s[1] + pose[2], s[2]);
  const Eigen::Vector3d Xr = X - C;
  // Exp(dw): Rodrigues, with the series for tiny angles (dw is a correction about the reference rotation R0).
  const double th2 = w.squaredNorm(), th = std::sqrt(th2);
  const Eigen::Matrix3d W = Skew(w), W2 = W * W;
  double a, b, cl;  // Exp = I + a W + b W^2; J_l = I + b W + cl W^2
  if (th < 1e-4) {
    a = 1.0 - th2 / 6.0;
    b = 0.5 - th2 / 24.0;
    cl = 1.0 / 6.0 - th2 / 120.0;
  } else {
    a = std::sin(th) / th;
    b = (1.0 - std::cos(th)) / th2;
    cl = (th - std::sin(th)) / (th2 * th);
  }
  const Eigen::Matrix3d Rw = Eigen::Matrix3d::Identity() + a * W + b * W2;
  const Eigen::Vector3d y = Rw * Xr;
  const Eigen::Vector3d Xc = R0_ * y;
  if (!(Xc[2] > 0.0)) return false;
  Eigen::Matrix<double, 2, 3> Jp;
  const Eigen::Vector2d uv = intr_->Project(Xc, jacobians ? &Jp : nullptr);
  residuals[0] = uv[0] - u_;
  residuals[1] = uv[1] - v_;
  if (jacobians == nullptr) return true;
  const Eigen::Matrix<double, 2, 3> JR = Jp * R0_;  // d(uv)/dy
  const Eigen::Matrix<double, 2, 3> JX = JR * Rw;   // d(uv)/dX = d(uv)/dXr
  using RowMajor23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix3d dX;
    dX.col(0) = Eigen::Vector3d(-sn * s[0] - c * s[1], c * s[0] - sn * s[1], 0.0);
    dX.col(1) = Eigen::Vector3d::UnitX();
    dX.col(2) = Eigen::Vector3d::UnitY();
    Eigen::Map<RowMajor23>{jacobians[0]} = JX * dX;
  }
  if (jacobians[1] != nullptr) {
    const Eigen::Matrix3d Jl = Eigen::Matrix3d::Identity() + b * W + cl * W2;
    Eigen::Map<RowMajor23>{jacobians[1]} = -JR * Skew(y) * Jl;
  }
  if (jacobians[2] != nullptr) Eigen::Map<RowMajor23>{jacobians[2]} = -JX;
  if (jacobians[3] != nullptr) {
    Eigen::Matrix3d Rz;
    Rz << c, -sn, 0, sn, c, 0, 0, 0, 1;
    Eigen::Map<RowMajor23>{jacobians[3]} = JX * Rz;
  }
  return true;
}

}  // namespace rigrecon::planar
