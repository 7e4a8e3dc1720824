#include "refplane/refplane_reference.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "common/check.h"
#include "refplane/refplane_geometry.h"

namespace rigrecon::refplane {

ReferenceGeometry SquareReference(double side) {
  const double s = side / 2;
  return {Eigen::Vector2d(-s, s), Eigen::Vector2d(s, s), Eigen::Vector2d(s, -s), Eigen::Vector2d(-s, -s)};
}

ReferenceGeometry ParseReferenceGeometry(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError("--reference-geometry: '" + item + "' is not a number (expected x0,y0,x1,y1,x2,y2,x3,y3)");
    }
  }
  if (v.size() != 8) {
    throw InputError("--reference-geometry: expected 8 numbers x0,y0,x1,y1,x2,y2,x3,y3 (plane coordinates of the 4 "
                     "reference points), got " + std::to_string(v.size()));
  }
  ReferenceGeometry g;
  for (int k = 0; k < 4; ++k) g[k] = Eigen::Vector2d(v[2 * k], v[2 * k + 1]);
  return g;
}

std::array<Eigen::Vector3d, 4> ReferenceWorldPoints(const ReferenceGeometry& g) {
  std::array<Eigen::Vector3d, 4> w;
  for (int k = 0; k < 4; ++k) w[k] << g[k], 0.0;
  return w;
}

ReferencePose PoseFromReference(const Eigen::Matrix3d& K, const std::array<Eigen::Vector2d, 4>& x,
                                const ReferenceGeometry& geometry) {
  ReferencePose pose;
  // DLT homography G (pixels <- plane coordinates; 4 points: exact), both sides Hartley-normalised.
  const Eigen::Matrix3d t = HartleyNormalization({x[0], x[1], x[2], x[3]});
  const Eigen::Matrix3d u = HartleyNormalization({geometry[0], geometry[1], geometry[2], geometry[3]});
  Eigen::Matrix<double, 8, 9> a;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = t * x[k].homogeneous();
    const Eigen::Vector3d q = u * geometry[k].homogeneous();
    a.row(2 * k) << 0, 0, 0, -p[2] * q.transpose(), p[1] * q.transpose();
    a.row(2 * k + 1) << p[2] * q.transpose(), 0, 0, 0, -p[0] * q.transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix<double, 8, 9>> svd(a, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[7] > 1e-9 * sv[0])) return pose;
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h.segment<3>(0).transpose(), h.segment<3>(3).transpose(), h.segment<3>(6).transpose();
  Eigen::Matrix3d m = K.inverse() * t.inverse() * hn * u;  // ~ [r1 r2 t]
  const double scale = 0.5 * (m.col(0).norm() + m.col(1).norm());
  if (!(scale > 0) || !m.allFinite()) return pose;
  m /= scale;
  if (m(2, 2) < 0) m = -m;  // reference in front: t_z > 0
  Eigen::Matrix3d r;
  r << m.col(0), m.col(1), m.col(0).cross(m.col(1));
  Eigen::Matrix3d R = NearestRotation(r);
  Eigen::Vector3d tr = m.col(2);
  // Gauss-Newton on (R, t) for the reprojection of the declared corners (docs/math.md §B.12): 8 residuals, 6
  // parameters, R <- exp([w]x) R. y = R W_k + t, p = K y, u = (p_0, p_1) / p_2.
  const std::array<Eigen::Vector3d, 4> w = ReferenceWorldPoints(geometry);
  auto residuals = [&](const Eigen::Matrix3d& R_, const Eigen::Vector3d& tr_, Eigen::Matrix<double, 8, 6>* J) {
    Eigen::Matrix<double, 8, 1> res;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d ry = R_ * w[k];
      const Eigen::Vector3d p = K * (ry + tr_);
      res.segment<2>(2 * k) = p.head<2>() / p[2] - x[k];
      if (J == nullptr) continue;
      Eigen::Matrix<double, 2, 3> du_dp;
      du_dp << 1 / p[2], 0, -p[0] / (p[2] * p[2]), 0, 1 / p[2], -p[1] / (p[2] * p[2]);
      Eigen::Matrix3d neg_skew;  // d(exp([w]x) R W)/dw at w = 0 is -[R W]x
      neg_skew << 0, ry[2], -ry[1], -ry[2], 0, ry[0], ry[1], -ry[0], 0;
      J->block<2, 3>(2 * k, 0) = du_dp * K * neg_skew;
      J->block<2, 3>(2 * k, 3) = du_dp * K;
    }
    return res;
  };
  Eigen::Matrix<double, 8, 6> J;
  double cost = residuals(R, tr, nullptr).squaredNorm();
  for (int it = 0; it < 20 && std::isfinite(cost); ++it) {
    const Eigen::Matrix<double, 8, 1> res = residuals(R, tr, &J);
    const Eigen::Matrix<double, 6, 1> step = (J.transpose() * J).ldlt().solve(-J.transpose() * res);
    if (!step.allFinite()) break;
    const double angle = step.head<3>().norm();
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, step.head<3>() / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d R_new = dR * R;
    const Eigen::Vector3d t_new = tr + step.tail<3>();
    const double c_new = residuals(R_new, t_new, nullptr).squaredNorm();
    if (!(c_new < cost)) break;  // converged (or no descent: keep the best)
    const bool small = cost - c_new <= 1e-14 * (1 + cost);
    R = R_new, tr = t_new, cost = c_new;
    if (small) break;
  }
  if (!std::isfinite(cost)) return pose;
  pose.inconsistency = std::sqrt(cost / 4);  // RMS over the 4 corners, px
  pose.R_camera_world = R;
  pose.center_world = -R.transpose() * tr;
  pose.ok = true;
  return pose;
}

ReferenceCalibration CalibrateFromReference(std::vector<View>* views, const std::array<std::string, 4>& reference,
                                            const ReferenceGeometry& geometry, double max_inconsistency_px) {
  ReferenceCalibration cal;
  const std::string name = reference[0] + "," + reference[1] + "," + reference[2] + "," + reference[3];
  std::vector<double> inc;
  for (View& v : *views) {
    if (!v.K) continue;
    std::array<Eigen::Vector2d, 4> x;
    bool all = true;
    for (int k = 0; k < 4 && all; ++k) {
      auto it = v.points.find(reference[k]);
      all = it != v.points.end();
      if (all) x[k] = it->second;
    }
    if (!all) continue;
    const ReferencePose pose = PoseFromReference(*v.K, x, geometry);
    if (!pose.ok) continue;
    v.R_camera_world = pose.R_camera_world;
    inc.push_back(pose.inconsistency);
  }
  cal.views_with_pose = static_cast<int>(inc.size());
  if (inc.empty()) {
    cal.message = "reference " + name + ": no view with K sees all four reference points (non-degenerate)";
    return cal;
  }
  std::nth_element(inc.begin(), inc.begin() + inc.size() / 2, inc.end());
  cal.median_inconsistency = inc[inc.size() / 2];
  if (!(cal.median_inconsistency <= max_inconsistency_px)) {
    std::ostringstream m;
    m << "reference " << name << ": the images contradict its declared geometry (median reprojection RMS of the "
         "declared corners at their best pose "
      << cal.median_inconsistency << " px > " << max_inconsistency_px << " px over " << cal.views_with_pose
      << " views; check the corner order, the side lengths or K)";
    cal.message = m.str();
    return cal;
  }
  cal.ok = true;
  return cal;
}

}  // namespace rigrecon::refplane
