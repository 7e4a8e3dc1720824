#include "refplane/refplane_geometry.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "refplane/refplane_reference.h"

namespace rigrecon::refplane {

Eigen::Matrix3d HartleyNormalization(const std::vector<Eigen::Vector2d>& x) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : x) c += p;
  c /= std::max<size_t>(1, x.size());
  double d = 0;
  for (const auto& p : x) d += (p - c).norm();
  d /= std::max<size_t>(1, x.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d t;
  t << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return t;
}

std::optional<Eigen::Matrix3d> BasisHomography(const std::array<Eigen::Vector2d, 4>& x, double collinearity_tolerance) {
  for (const auto& p : x)
    if (!p.allFinite()) return std::nullopt;
  const Eigen::Matrix3d t = HartleyNormalization({x[0], x[1], x[2], x[3]});
  std::array<Eigen::Vector3d, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = (t * x[k].homogeneous()).normalized();
  // Any three collinear -> degenerate basis (Eq 23 needs [p1 p2 p3] invertible and lam_k != 0).
  const int triples[4][3] = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  for (const auto& tr : triples) {
    Eigen::Matrix3d m;
    m << p[tr[0]], p[tr[1]], p[tr[2]];
    if (std::abs(m.determinant()) < collinearity_tolerance) return std::nullopt;
  }
  Eigen::Matrix3d m;
  m << p[0], p[1], p[2];
  const Eigen::Vector3d lam = m.partialPivLu().solve(p[3]);
  Eigen::Matrix3d hn;
  hn << lam[0] * p[0], lam[1] * p[1], lam[2] * p[2];
  Eigen::Matrix3d h = t.inverse() * hn;
  h /= h.norm();
  return h;
}

Eigen::Matrix<double, 2, 3> RayComplementRows(const Eigen::Vector3d& d) {
  // a = unit vector orthogonal to d built from the axis least aligned with d; b = d x a.
  int k = 0;
  d.cwiseAbs().minCoeff(&k);
  Eigen::Vector3d e = Eigen::Vector3d::Zero();
  e[k] = 1;
  const Eigen::Vector3d a = d.cross(e).normalized();
  const Eigen::Vector3d b = d.cross(a);
  Eigen::Matrix<double, 2, 3> rows;
  rows.row(0) = a.transpose();
  rows.row(1) = b.transpose();
  return rows;
}

namespace {

// The 4 proper sign choices of the columns of R = [s1 c1, s2 c2, s3 c3] with s1 s2 s3 = det-sign fix.
Eigen::Matrix3d ChooseSigns(const Eigen::Matrix3d& cols, const Eigen::Matrix3d* hint) {
  Eigen::Matrix3d r = cols;
  if (r.determinant() < 0) r.col(2) = -r.col(2);  // det R = +1 by the third column (B.7)
  if (hint == nullptr) return r;
  Eigen::Matrix3d best = r;
  double best_err = std::numeric_limits<double>::infinity();
  const double signs[4][3] = {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}};
  for (const auto& s : signs) {
    Eigen::Matrix3d c = r;
    for (int k = 0; k < 3; ++k) c.col(k) *= s[k];
    const double err = (c - *hint).norm();
    if (err < best_err) {
      best_err = err;
      best = c;
    }
  }
  return best;
}

}  // namespace

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Eigen::Matrix3d RotationFromVanishingPoints(const Eigen::Matrix3d& K, const Eigen::Vector3d& vx,
                                            const Eigen::Vector3d& vy, const Eigen::Vector3d& vz,
                                            const Eigen::Matrix3d* R_hint) {
  const Eigen::Matrix3d kinv = K.inverse();
  Eigen::Matrix3d cols;
  cols << (kinv * vx).normalized(), (kinv * vy).normalized(), (kinv * vz).normalized();
  return NearestRotation(ChooseSigns(cols, R_hint));
}

VanishingPointCalibration CalibrateFromVanishingPoints(const Eigen::Vector3d& vx, const Eigen::Vector3d& vy,
                                                       const Eigen::Vector3d& vz, const Eigen::Matrix3d* R_hint) {
  VanishingPointCalibration out;
  // Scale the vanishing points for conditioning: w is solved for the image scaled by 1/s.
  double s = 0;
  int finite = 0;
  for (const Eigen::Vector3d* v : {&vx, &vy, &vz}) {
    if (std::abs((*v)[2]) > 1e-12 * v->norm()) {
      s += v->head<2>().norm() / std::abs((*v)[2]);
      ++finite;
    }
  }
  s = finite > 0 ? s / finite : 1.0;
  if (!(s > 0)) s = 1.0;
  const Eigen::Matrix3d sc = Eigen::Vector3d(1 / s, 1 / s, 1).asDiagonal();
  const Eigen::Vector3d v[3] = {(sc * vx).normalized(), (sc * vy).normalized(), (sc * vz).normalized()};
  // v_a^T w v_b = 0 for (a,b) = (x,y), (x,z), (y,z); unknowns (w11, w13, w23, w33) (docs/math.md §B.7).
  Eigen::Matrix<double, 3, 4> a;
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int r = 0; r < 3; ++r) {
    const Eigen::Vector3d& p = v[pairs[r][0]];
    const Eigen::Vector3d& q = v[pairs[r][1]];
    a.row(r) << p[0] * q[0] + p[1] * q[1], p[0] * q[2] + p[2] * q[0], p[1] * q[2] + p[2] * q[1], p[2] * q[2];
  }
  Eigen::JacobiSVD<Eigen::Matrix<double, 3, 4>> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d w = svd.matrixV().col(3);
  if (std::abs(w[0]) < 1e-14) return out;
  const double u0 = -w[1] / w[0], v0 = -w[2] / w[0];
  const double f2 = w[3] / w[0] - u0 * u0 - v0 * v0;
  if (!(f2 > 0) || !std::isfinite(f2)) return out;
  const double f = std::sqrt(f2);
  out.K << s * f, 0, s * u0, 0, s * f, s * v0, 0, 0, 1;
  out.focal_px = s * f;
  out.R_camera_world = RotationFromVanishingPoints(out.K, vx, vy, vz, R_hint);
  out.ok = out.K.allFinite() && out.R_camera_world.allFinite();
  return out;
}

std::optional<Eigen::Matrix3d> RotationFromSquare(const Eigen::Matrix3d& K, const std::array<Eigen::Vector2d, 4>& x) {
  const ReferencePose pose = PoseFromReference(K, x, SquareReference(2.0));  // corners (+-1, +-1)
  if (!pose.ok) return std::nullopt;
  return pose.R_camera_world;
}

}  // namespace rigrecon::refplane
