#include "refplane/refplane_metric_frame.h"

#include <cmath>
#include <sstream>

#include <Eigen/Dense>

namespace rigrecon::refplane {
namespace {

bool Finite(const Eigen::MatrixXd& m) { return m.allFinite(); }

std::string Fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

}  // namespace

bool RegaugeToReference(const std::array<Eigen::Vector3d, 4>& w, RefPlaneResult* r) {
  if (r->frame_kind != FrameKind::kMetric) return false;
  std::array<Eigen::Vector3d, 4> x;
  for (int k = 0; k < 4; ++k) {
    auto it = r->points.find(r->reference[static_cast<std::size_t>(k)]);
    if (it == r->points.end() || !it->second.allFinite()) return false;
    x[static_cast<std::size_t>(k)] = it->second;
  }
  // Umeyama: centred 3x4 matrices, covariance C = Wc Xc^T / 4 = U D V^T, R = U diag(1, 1, det(U V^T)) V^T,
  // s = trace(D S) / var(X) (S the sign correction), t = mean W - s R mean X.
  Eigen::Vector3d mx = Eigen::Vector3d::Zero(), mw = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) mx += x[static_cast<std::size_t>(k)] / 4, mw += w[static_cast<std::size_t>(k)] / 4;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    cov += (w[k] - mw) * (x[k] - mx).transpose() / 4;
    var += (x[k] - mx).squaredNorm() / 4;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  // Planar reference: rank 2 is enough (the third axis follows from the determinant); collinear is not.
  if (!(var > 0) || !(d[1] > 1e-12 * d[0])) return false;
  Eigen::Vector3d sign(1, 1, (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1);
  const Eigen::Matrix3d R = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();
  const double s = d.dot(sign) / var;
  if (!(s > 0) || !std::isfinite(s)) return false;
  const Eigen::Vector3d t = mw - s * R * mx;
  for (auto& [id, p] : r->points) p = s * R * p + t;
  for (auto& [id, p] : r->plane_points) p = R * p;  // directions (W = 0)
  for (ViewResult& v : r->views) {
    v.center = s * R * v.center + t;
    const Eigen::Matrix3d left = v.P.leftCols<3>() * R.transpose();
    v.P << left, -left * v.center;
    v.H = v.H * R.transpose();
  }
  return true;
}

bool SnapToReference(const std::array<Eigen::Vector3d, 4>& w, RefPlaneResult* r) {
  if (r->frame_kind != FrameKind::kMetric) return false;
  for (const std::string& id : r->reference)
    if (!r->points.count(id)) return false;
  for (std::size_t k = 0; k < 4; ++k) r->points[r->reference[k]] = w[k];
  return true;
}

std::optional<Eigen::Matrix4d> CameraPose(const RefPlaneResult& r, const ViewResult& v) {
  if (r.frame_kind != FrameKind::kMetric || !v.P.allFinite() || !v.center.allFinite()) return std::nullopt;
  Eigen::Matrix3d m = v.P.leftCols<3>();
  const double det = m.determinant();
  if (!(std::abs(det) > 0)) return std::nullopt;
  if (det < 0) m = -m;  // P up to sign
  // m = K R: row 3 = R_3 (K_33 = 1, up to scale), row 2 = fy R_2 + cy R_3, row 1 = fx R_1 + s R_2 + cx R_3.
  Eigen::Matrix3d R;
  R.row(2) = m.row(2).normalized();
  R.row(1) = (m.row(1) - m.row(1).dot(R.row(2)) * R.row(2)).normalized();
  R.row(0) = R.row(1).cross(R.row(2));
  if (!R.allFinite()) return std::nullopt;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = -R * v.center;
  return T;
}

Eigen::Matrix4d SquareTagFrame(const std::array<Eigen::Vector3d, 4>& c) {
  const Eigen::Vector3d x = (c[1] - c[0]).normalized();
  const Eigen::Vector3d y0 = c[0] - c[3];
  const Eigen::Vector3d y = (y0 - y0.dot(x) * x).normalized();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 0) = x;
  T.block<3, 1>(0, 1) = y;
  T.block<3, 1>(0, 2) = x.cross(y);
  T.block<3, 1>(0, 3) = (c[0] + c[1] + c[2] + c[3]) / 4;
  return T;
}

Plausibility CheckPlausibility(const RefPlaneResult& r, const std::vector<View>& views,
                               const std::array<Eigen::Vector3d, 4>& w, const PlausibilityOptions& o) {
  Plausibility p;
  auto fail = [&p](const std::string& m, bool finite = true) {
    p.ok = false;
    p.finite = finite;
    p.message = m;
    return p;
  };
  for (const auto& [id, x] : r.points)
    if (!Finite(x)) return fail("point " + id + " is not finite", false);
  for (const auto& [id, x] : r.plane_points)
    if (!Finite(x)) return fail("plane point " + id + " is not finite", false);
  for (const ViewResult& v : r.views)
    if (!Finite(v.center) || !Finite(v.P)) return fail("camera " + v.camera + " is not finite", false);
  if (r.frame_kind != FrameKind::kMetric) return p;

  Eigen::Vector3d mw = Eigen::Vector3d::Zero();
  for (const auto& x : w) mw += x / 4;
  double radius = 0;
  for (const auto& x : w) radius += (x - mw).squaredNorm() / 4;
  radius = std::sqrt(radius);
  const double limit = o.max_extent * radius;
  for (const auto& [id, x] : r.points)
    if ((x - mw).norm() > limit)
      return fail("point " + id + " is " + Fmt((x - mw).norm()) + " from the reference (limit " + Fmt(limit) + ")");
  for (const ViewResult& v : r.views) {
    if ((v.center - mw).norm() > limit)
      return fail("camera " + v.camera + " is " + Fmt((v.center - mw).norm()) + " from the reference (limit " +
                  Fmt(limit) + ")");
    if (v.input_index < 0 || v.input_index >= static_cast<int>(views.size())) continue;
    // P = K R [I | -C] up to a scale: depth = (P (X, 1))_3 / |P_3,left| times the sign of det(P_left).
    const Eigen::Matrix3d left = v.P.leftCols<3>();
    const double scale = left.row(2).norm() * (left.determinant() < 0 ? -1.0 : 1.0);
    if (!(std::abs(scale) > 0)) return fail("camera " + v.camera + " has a singular P", false);
    for (const auto& [id, uv] : views[static_cast<std::size_t>(v.input_index)].points) {
      auto it = r.points.find(id);
      if (it == r.points.end()) continue;
      const double depth = (v.P * it->second.homogeneous())[2] / scale;
      if (!(depth > o.min_depth_fraction * (it->second - v.center).norm()))
        return fail("point " + id + " is behind camera " + v.camera + " (depth " + Fmt(depth) + ")");
    }
  }
  return p;
}

Plausibility DemoteImplausible(const std::vector<View>& views, const std::array<Eigen::Vector3d, 4>& w,
                               RefPlaneResult* r, const PlausibilityOptions& o) {
  const Plausibility p = CheckPlausibility(*r, views, w, o);
  if (p.ok || !(r->status == Status::kOk || r->status == Status::kNotConverged)) return p;
  r->status = p.finite ? Status::kIllConditioned : Status::kNumericalFailure;
  const std::string why = std::string(p.finite ? "implausible geometry: " : "") + p.message;
  r->message = r->message.empty() ? why : r->message + "; " + why;
  r->status_change = r->status_change.empty() ? why : r->status_change + "; " + why;
  return p;
}

}  // namespace rigrecon::refplane
