#include "planar/perspective_eval.h"

#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Dense>

namespace rigrecon::planar {
namespace {

const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();

}  // namespace

namespace {

PerspectiveErrors Evaluate(const PerspectivePlanarSolution& est, const PerspectivePlanarSolution& gt, bool fixed_scale,
                           PerspectivePlanarSolution* aligned_out) {
  PerspectiveErrors e;
  // Matches.
  std::map<int64_t, Eigen::Index> gt_frame;
  for (std::size_t f = 0; f < gt.utimes.size(); ++f) gt_frame[gt.utimes[f]] = static_cast<Eigen::Index>(f);
  std::vector<std::pair<Eigen::Index, Eigen::Index>> frames;  // (est, gt)
  for (std::size_t f = 0; f < est.utimes.size(); ++f) {
    auto it = gt_frame.find(est.utimes[f]);
    if (it != gt_frame.end()) frames.emplace_back(static_cast<Eigen::Index>(f), it->second);
  }
  struct PointMatch {
    std::size_t cam;  // estimate camera
    Eigen::Index n;   // estimate point
    Eigen::Vector3d truth;
  };
  std::vector<PointMatch> points;
  std::vector<int> cam_gt(est.cameras.size(), -1);
  for (std::size_t k = 0; k < est.cameras.size(); ++k) {
    for (std::size_t j = 0; j < gt.cameras.size(); ++j)
      if (gt.cameras[j].id == est.cameras[k].id) cam_gt[k] = static_cast<int>(j);
    for (std::size_t n = 0; n < est.cameras[k].point_ids.size(); ++n) {
      const std::string& id = est.cameras[k].point_ids[n];
      bool found = false;
      for (std::size_t pass = 0; pass < 2 && !found; ++pass)
        for (std::size_t j = 0; j < gt.cameras.size() && !found; ++j) {
          if ((pass == 0) != (static_cast<int>(j) == cam_gt[k])) continue;
          const auto& g = gt.cameras[j];
          for (std::size_t m = 0; m < g.point_ids.size(); ++m)
            if (g.point_ids[m] == id) {
              points.push_back({k, static_cast<Eigen::Index>(n), g.points.col(static_cast<Eigen::Index>(m))});
              found = true;
              break;
            }
        }
    }
  }
  e.num_frames = static_cast<int>(frames.size());
  e.num_points = static_cast<int>(points.size());
  if (frames.size() < 2 || points.empty()) {
    e.message = "fewer than 2 common frames or no common point";
    return e;
  }
  // Angle offset: circular mean of alpha_gt - alpha_est.
  double cs = 0.0, sn = 0.0;
  for (const auto& [fe, fg] : frames) {
    cs += std::cos(gt.angle[fg] - est.angle[fe]);
    sn += std::sin(gt.angle[fg] - est.angle[fe]);
  }
  const double c = std::atan2(sn, cs);
  // Linear LS in x = (p, q, d_S, d_P): points A_S s_e + d_S = s_g, frames R(c) A_S t_e + d_P - R(alpha_g) d_S = t_g,
  // A_S = p I + q J.
  const Eigen::Index rows = 2 * static_cast<Eigen::Index>(points.size() + frames.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, 6);
  Eigen::VectorXd b(rows);
  Eigen::Index r = 0;
  for (const auto& pm : points) {
    const Eigen::Vector2d s = est.cameras[pm.cam].points.col(pm.n).head<2>();
    A.block<2, 1>(r, 0) = s;
    A.block<2, 1>(r, 1) = kJ * s;
    A.block<2, 2>(r, 2).setIdentity();
    b.segment<2>(r) = pm.truth.head<2>();
    r += 2;
  }
  for (const auto& [fe, fg] : frames) {
    const Eigen::Vector2d t = est.t.col(fe);
    const Eigen::Matrix2d Rc = PlanarRotation(c);
    A.block<2, 1>(r, 0) = Rc * t;
    A.block<2, 1>(r, 1) = Rc * kJ * t;
    A.block<2, 2>(r, 2) = -PlanarRotation(gt.angle[fg]);
    A.block<2, 2>(r, 4).setIdentity();
    b.segment<2>(r) = gt.t.col(fg);
    r += 2;
  }
  Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  if (fixed_scale) {
    const double s = std::hypot(x[0], x[1]);
    if (s > 0.0) {
      x[0] /= s;
      x[1] /= s;
    }
    const Eigen::VectorXd rhs = b - A.leftCols<2>() * x.head<2>();
    x.tail<4>() = A.rightCols<4>().colPivHouseholderQr().solve(rhs);
  }
  const double sig = std::hypot(x[0], x[1]);
  if (!(sig > 0.0) || !x.allFinite()) {
    e.message = "degenerate alignment";
    return e;
  }
  e.scale = sig;
  const double thS = std::atan2(x[1], x[0]);
  const Eigen::Matrix2d AS = x[0] * Eigen::Matrix2d::Identity() + x[1] * kJ;
  const Eigen::Vector2d dS = x.segment<2>(2), dP = x.segment<2>(4);
  const Eigen::Matrix3d Rw = RotationAboutZ(c + thS);

  PerspectivePlanarSolution al = est;
  for (Eigen::Index f = 0; f < al.angle.size(); ++f) {
    al.angle[f] = std::remainder(est.angle[f] + c, 2.0 * M_PI);
    al.t.col(f) = PlanarRotation(c) * AS * est.t.col(f) + dP - PlanarRotation(al.angle[f]) * dS;
  }
  std::vector<double> beta(est.cameras.size(), 0.0);
  std::vector<int> nbeta(est.cameras.size(), 0);
  for (const auto& pm : points) {
    beta[pm.cam] += pm.truth.z() - sig * est.cameras[pm.cam].points(2, pm.n);
    ++nbeta[pm.cam];
  }
  for (std::size_t k = 0; k < al.cameras.size(); ++k) {
    if (nbeta[k] > 0) beta[k] /= nbeta[k];
    auto& ck = al.cameras[k];
    const auto& ce = est.cameras[k];
    ck.points.topRows<2>() = (AS * ce.points.topRows<2>()).colwise() + dS;
    ck.points.row(2) = (sig * ce.points.row(2)).array() + beta[k];
    const Eigen::Matrix3d R = ce.T_camera_rig.topLeftCorner<3, 3>() * Rw.transpose();
    ck.T_camera_rig.topLeftCorner<3, 3>() = R;
    ck.T_camera_rig.topRightCorner<3, 1>() =
        sig * ce.T_camera_rig.topRightCorner<3, 1>() - R * Eigen::Vector3d(dP.x(), dP.y(), beta[k]);
  }

  // Errors.
  double a2 = 0.0, t2 = 0.0, ts2 = 0.0;
  const Eigen::Vector2d tm = gt.t.rowwise().mean();
  for (const auto& [fe, fg] : frames) {
    const double da = std::abs(std::remainder(al.angle[fe] - gt.angle[fg], 2.0 * M_PI));
    e.angle_max_rad = std::max(e.angle_max_rad, da);
    a2 += da * da;
    t2 += (al.t.col(fe) - gt.t.col(fg)).squaredNorm();
    ts2 += (gt.t.col(fg) - tm).squaredNorm();
  }
  const double nf = static_cast<double>(frames.size());
  e.angle_rms_rad = std::sqrt(a2 / nf);
  e.t_rms = std::sqrt(t2 / nf);
  e.t_rel = ts2 > 0.0 ? e.t_rms / std::sqrt(ts2 / nf) : e.t_rms;
  Eigen::Vector3d pm_mean = Eigen::Vector3d::Zero();
  for (const auto& pm : points) pm_mean += pm.truth;
  pm_mean /= static_cast<double>(points.size());
  double p2 = 0.0, ps2 = 0.0;
  for (const auto& pm : points) {
    p2 += (al.cameras[pm.cam].points.col(pm.n) - pm.truth).squaredNorm();
    ps2 += (pm.truth - pm_mean).squaredNorm();
  }
  e.points_rms = std::sqrt(p2 / static_cast<double>(points.size()));
  e.points_rel = ps2 > 0.0 ? e.points_rms / std::sqrt(ps2 / static_cast<double>(points.size())) : e.points_rms;
  for (std::size_t k = 0; k < al.cameras.size(); ++k) {
    if (cam_gt[k] < 0) continue;
    ++e.num_cameras;
    const auto& g = gt.cameras[static_cast<std::size_t>(cam_gt[k])];
    const Eigen::Matrix3d Rg = g.T_camera_rig.topLeftCorner<3, 3>();
    const Eigen::Matrix3d Ra = al.cameras[k].T_camera_rig.topLeftCorner<3, 3>();
    const double ang = Eigen::AngleAxisd(Rg * Ra.transpose()).angle() * 180.0 / M_PI;
    e.camera_orientation_max_deg = std::max(e.camera_orientation_max_deg, ang);
    const Eigen::Vector3d Cg = -Rg.transpose() * g.T_camera_rig.topRightCorner<3, 1>();
    const Eigen::Vector3d Ca = -Ra.transpose() * al.cameras[k].T_camera_rig.topRightCorner<3, 1>();
    // Distance to the camera's points, mean over the truth's frames.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (Eigen::Index f = 0; f < gt.angle.size(); ++f)
      centroid += (RotationAboutZ(gt.angle[f]) * g.points).rowwise().mean() + Eigen::Vector3d(gt.t(0, f), gt.t(1, f), 0.0);
    centroid /= static_cast<double>(std::max<Eigen::Index>(gt.angle.size(), 1));
    const double dist = g.points.cols() > 0 ? (Cg - centroid).norm() : Cg.norm();
    e.camera_position_max = std::max(e.camera_position_max, (Ca - Cg).norm());
    e.camera_position_rel_max = std::max(e.camera_position_rel_max, (Ca - Cg).norm() / dist);
  }
  e.valid = true;
  if (aligned_out != nullptr) *aligned_out = std::move(al);
  return e;
}

}  // namespace

PerspectiveErrors EvaluatePerspectiveSolution(const PerspectivePlanarSolution& est, const PerspectivePlanarSolution& gt,
                                              bool fixed_scale, PerspectivePlanarSolution* aligned_out) {
  // Both signs of the axis (the rotation Rx(pi) of rig and object frames; docs/math.md §D.1), the better kept.
  PerspectivePlanarSolution flipped = est;
  const Eigen::Matrix3d Rx = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  flipped.angle = -est.angle;
  flipped.t.row(1) *= -1.0;
  for (auto& c : flipped.cameras) {
    c.points = Rx * c.points;
    c.T_camera_rig.topLeftCorner<3, 3>() = c.T_camera_rig.topLeftCorner<3, 3>() * Rx;
  }
  PerspectivePlanarSolution a0, a1;
  const PerspectiveErrors e0 = Evaluate(est, gt, fixed_scale, &a0);
  const PerspectiveErrors e1 = Evaluate(flipped, gt, fixed_scale, &a1);
  auto total = [](const PerspectiveErrors& e) {
    return e.valid ? e.angle_rms_rad + e.t_rel + e.points_rel : std::numeric_limits<double>::infinity();
  };
  const bool second = total(e1) < total(e0);
  if (aligned_out != nullptr) *aligned_out = second ? a1 : a0;
  return second ? e1 : e0;
}

}  // namespace rigrecon::planar
