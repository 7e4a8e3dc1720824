// Cost functions of the planar refinement (planar_refinement.cc), in a header so that the tests can check the
// analytic Jacobians against automatic differentiation.
//
// Residual of one image point x = (u, v) of camera k at frame f (MATH A.0, scaled orthographic camera):
//   r = rho R2(omega) (R(e3, alpha) s + (t, 0)) + b - x            (2)
// R2 = first two rows of the camera rotation R(omega) (angle-axis omega), rho = exp(log_rho) > 0 px per unit.
// Parameter blocks, 3 parameters each (so Ceres' Schur eliminator runs its fixed-size <2, 3, 3> kernel):
//   pose  (alpha, t1, t2)      frame f: rotation angle about the axis e3 (rad) and plane translation
//   omega (3)                  camera k: angle-axis of the rotation rig frame -> camera
//   sb    (log rho, b1, b2)    camera k: log scale and image offset (px)
//   s     (3)                  object point in the object frame
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

namespace rigrecon::planar::internal {

// Reference (automatic differentiation): the residual written once, templated.
struct AffineReprojection {
  AffineReprojection(double u, double v) : u_(u), v_(v) {}
  template <typename T>
  bool operator()(const T* pose, const T* omega, const T* sb, const T* s, T* r) const {
    using std::cos;
    using std::exp;
    using std::sin;
    T R[9];  // column-major
    ceres::AngleAxisToRotationMatrix(omega, R);
    const T rho = exp(sb[0]);
    const T c = cos(pose[0]), sn = sin(pose[0]);
    const T X = c * s[0] - sn * s[1] + pose[1];
    const T Y = sn * s[0] + c * s[1] + pose[2];
    const T Z = s[2];
    r[0] = rho * (R[0] * X + R[3] * Y + R[6] * Z) + sb[1] - u_;
    r[1] = rho * (R[1] * X + R[4] * Y + R[7] * Z) + sb[2] - v_;
    return true;
  }
  double u_, v_;
};

// R(omega) and dR/domega_i of one camera (column-major 3x3), computed once per evaluation point instead of once
// per residual (the rotation and its derivatives were 40 % of the Jacobian evaluation with automatic
// differentiation).
struct CameraRotation {
  std::array<double, 3> omega{};
  std::array<double, 9> R{};
  std::array<std::array<double, 9>, 3> dR{};
  void Update(const double* w) {
    using Jet = ceres::Jet<double, 3>;
    const Jet aa[3] = {Jet(w[0], 0), Jet(w[1], 1), Jet(w[2], 2)};
    Jet r[9];
    ceres::AngleAxisToRotationMatrix(aa, r);
    for (int m = 0; m < 9; ++m) {
      R[static_cast<std::size_t>(m)] = r[m].a;
      for (int i = 0; i < 3; ++i) dR[static_cast<std::size_t>(i)][static_cast<std::size_t>(m)] = r[m].v[i];
    }
    omega = {w[0], w[1], w[2]};
  }
  bool Matches(const double* w) const { return w[0] == omega[0] && w[1] == omega[1] && w[2] == omega[2]; }
};

// Updates every camera's CameraRotation from its omega block before Ceres evaluates (single-threaded).
class CameraRotationCallback : public ceres::EvaluationCallback {
 public:
  CameraRotationCallback(std::vector<CameraRotation>* cameras, std::vector<const double*> omegas)
      : cameras_(cameras), omegas_(std::move(omegas)) {}
  void PrepareForEvaluation(bool /*evaluate_jacobians*/, bool /*new_evaluation_point*/) override {
    for (std::size_t k = 0; k < omegas_.size(); ++k) (*cameras_)[k].Update(omegas_[k]);
  }

 private:
  std::vector<CameraRotation>* cameras_;
  std::vector<const double*> omegas_;
};

// The same residual with analytic Jacobians. Uses the camera's precomputed rotation when it was computed for
// this omega (the normal case, CameraRotationCallback), else computes it here (e.g. numeric differentiation
// in a gradient check perturbs omega without a callback), so it is correct either way.
class AnalyticAffineReprojection : public ceres::SizedCostFunction<2, 3, 3, 3, 3> {
 public:
  AnalyticAffineReprojection(double u, double v, const CameraRotation* camera) : u_(u), v_(v), camera_(camera) {}

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double* pose = p[0];
    const double* omega = p[1];
    const double* sb = p[2];
    const double* s = p[3];
    CameraRotation local;
    const CameraRotation* cam = camera_;
    if (cam == nullptr || !cam->Matches(omega)) {
      local.Update(omega);
      cam = &local;
    }
    const auto& R = cam->R;  // column-major: R(i, j) = R[3 j + i]
    const double rho = std::exp(sb[0]);
    const double c = std::cos(pose[0]), sn = std::sin(pose[0]);
    const double X[3] = {c * s[0] - sn * s[1] + pose[1], sn * s[0] + c * s[1] + pose[2], s[2]};
    // y = R2 X
    const double y0 = R[0] * X[0] + R[3] * X[1] + R[6] * X[2];
    const double y1 = R[1] * X[0] + R[4] * X[1] + R[7] * X[2];
    r[0] = rho * y0 + sb[1] - u_;
    r[1] = rho * y1 + sb[2] - v_;
    if (J == nullptr) return true;
    // rho R2 v for a 3-vector v, into column `col` of a row-major 2x3 block.
    auto put = [&](double* block, int col, double v0, double v1, double v2) {
      block[col] = rho * (R[0] * v0 + R[3] * v1 + R[6] * v2);
      block[3 + col] = rho * (R[1] * v0 + R[4] * v1 + R[7] * v2);
    };
    if (J[0]) {  // d/d(alpha, t1, t2): dX/dalpha = (-sn s0 - c s1, c s0 - sn s1, 0), dX/dt = e1, e2
      put(J[0], 0, -sn * s[0] - c * s[1], c * s[0] - sn * s[1], 0.0);
      put(J[0], 1, 1.0, 0.0, 0.0);
      put(J[0], 2, 0.0, 1.0, 0.0);
    }
    if (J[1]) {  // d/domega_i = rho (dR_i)2 X
      for (int i = 0; i < 3; ++i) {
        const auto& d = cam->dR[static_cast<std::size_t>(i)];
        J[1][i] = rho * (d[0] * X[0] + d[3] * X[1] + d[6] * X[2]);
        J[1][3 + i] = rho * (d[1] * X[0] + d[4] * X[1] + d[7] * X[2]);
      }
    }
    if (J[2]) {  // d/d(log rho, b1, b2) = [rho y, e1, e2]
      J[2][0] = rho * y0;
      J[2][1] = 1.0;
      J[2][2] = 0.0;
      J[2][3] = rho * y1;
      J[2][4] = 0.0;
      J[2][5] = 1.0;
    }
    if (J[3]) {  // d/ds = rho R2 R(e3, alpha)
      put(J[3], 0, c, sn, 0.0);
      put(J[3], 1, -sn, c, 0.0);
      put(J[3], 2, 0.0, 0.0, 1.0);
    }
    return true;
  }

 private:
  double u_, v_;
  const CameraRotation* camera_;
};

}  // namespace rigrecon::planar::internal
