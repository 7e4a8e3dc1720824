#include "reconstruct/continuity.h"

#include <cmath>

#include <Eigen/Core>
#include <Eigen/LU>  // 3x3 inverse() only

#include "linalg/linalg.h"

namespace rigrecon::reconstruct {
namespace {

Eigen::Matrix2d Rot2(double a) {
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

// M = (p I + q J) diag(1, eps), J = [[0, -1], [1, 0]].
Eigen::Matrix2d Similarity(double p, double q, int eps) {
  Eigen::Matrix2d m;
  m << p, -eps * q, q, eps * p;
  return m;
}

}  // namespace

const PlanarCamera* PlanarEstimate::FindCamera(const std::string& id) const {
  for (const PlanarCamera& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

void ToAxisFrame(PlanarEstimate* e) {
  Eigen::Matrix3d U;
  U.topRows<2>() = e->plane_basis.transpose();
  U.row(2) = e->axis.transpose();
  if ((U - Eigen::Matrix3d::Identity()).norm() < 1e-15) return;
  for (PlanarCamera& c : e->cameras) {
    c.P.leftCols<3>() = (c.P.leftCols<3>() * U.transpose()).eval();
    for (auto& [id, s] : c.points) s = U * s;
  }
  e->axis = Eigen::Vector3d::UnitZ();
  e->plane_basis << 1, 0, 0, 1, 0, 0;
}

RigAlignment AlignToRig(const PlanarEstimate& w, const RigModel& rig) {
  RigAlignment al;
  // (1) p, q, eps from Pi_win = Pi_rig M over the common cameras (4 equations each).
  std::vector<std::pair<const PlanarCamera*, const PlanarCamera*>> common;  // (window, rig)
  for (const PlanarCamera& c : w.cameras) {
    auto it = rig.cameras.find(c.id);
    if (it != rig.cameras.end()) common.push_back({&c, &it->second});
  }
  al.common_cameras = static_cast<int>(common.size());
  if (common.empty()) {
    al.message = "no camera in common with the rig estimate";
    return al;
  }
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Matrix2d D[2] = {Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, -1).asDiagonal()};
  Eigen::Matrix2d J;
  J << 0, -1, 1, 0;
  for (int e = 0; e < 2; ++e) {
    const int eps = e == 0 ? 1 : -1;
    Eigen::MatrixXd A(4 * common.size(), 2);
    Eigen::VectorXd y(4 * common.size());
    for (std::size_t i = 0; i < common.size(); ++i) {
      const Eigen::Matrix2d pr = common[i].second->P.leftCols<2>();
      const Eigen::Matrix2d pw = common[i].first->P.leftCols<2>();
      const Eigen::Matrix2d a1 = pr * D[e], a2 = pr * J * D[e];
      A.block(4 * i, 0, 4, 1) = Eigen::Map<const Eigen::Vector4d>(a1.data());
      A.block(4 * i, 1, 4, 1) = Eigen::Map<const Eigen::Vector4d>(a2.data());
      y.segment<4>(4 * i) = Eigen::Map<const Eigen::Vector4d>(pw.data());
    }
    const Eigen::Vector2d pq = linalg::SolveLeastSquares(A, y);
    const double res = (A * pq - y).norm();
    if (std::isfinite(res) && res < best) {
      best = res;
      al.eps = eps;
      al.sigma = pq.norm();
      al.phi = std::atan2(pq.y(), pq.x());
    }
  }
  if (!(al.sigma > 1e-12) || !std::isfinite(al.sigma)) {
    al.message = "degenerate camera planar parts (scale " + std::to_string(al.sigma) + ")";
    return al;
  }
  const Eigen::Matrix2d M = Similarity(al.sigma * std::cos(al.phi), al.sigma * std::sin(al.phi), al.eps);
  Eigen::Matrix3d G3 = Eigen::Matrix3d::Zero();
  G3.topLeftCorner<2, 2>() = M;
  G3(2, 2) = al.sigma;
  const Eigen::Matrix3d G3inv = G3.inverse();

  // (2) d_P (2) and gamma_k (one per window camera) from
  //     b_win - b_rig = C_rig[:, 0:2] d_P + C_rig[:, 2] gamma_k      (2 per common camera, px)
  //     rho_k (z_rig - sig z_win) = rho_k gamma_k                      (1 per common point, px)
  const int K = static_cast<int>(w.cameras.size());
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  auto col_of = [&](const std::string& id) {
    for (int k = 0; k < K; ++k) {
      if (w.cameras[static_cast<std::size_t>(k)].id == id) return 2 + k;
    }
    return -1;
  };
  for (const auto& [cw, cr] : common) {
    const int g = col_of(cw->id);
    for (int r = 0; r < 2; ++r) {
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
      row(0) = cr->P(r, 0);
      row(1) = cr->P(r, 1);
      row(g) = cr->P(r, 2);
      rows.push_back(row);
      rhs.push_back(cw->P(r, 3) - cr->P(r, 3));
    }
    const double rho = cr->rho > 0 ? cr->rho : 1.0;
    for (const auto& [id, s] : cw->points) {
      auto it = cr->points.find(id);
      if (it == cr->points.end()) continue;
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
      row(g) = rho;
      rows.push_back(row);
      rhs.push_back(rho * (it->second.z() - al.sigma * s.z()));
    }
  }
  // A tiny ridge on gamma keeps cameras without constraints at gamma = 0 (e.g. a new camera).
  for (int k = 0; k < K; ++k) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
    row(2 + k) = 1e-6;
    rows.push_back(row);
    rhs.push_back(0);
  }
  Eigen::MatrixXd A(rows.size(), 2 + K);
  Eigen::VectorXd y(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) = rows[i];
    y(static_cast<Eigen::Index>(i)) = rhs[i];
  }
  const Eigen::VectorXd x = linalg::SolveLeastSquares(A, y);
  al.d_P = x.head<2>();
  for (int k = 0; k < K; ++k) al.gamma[w.cameras[static_cast<std::size_t>(k)].id] = x(2 + k);

  // (3) psi, d_S: x_rig ~ R(psi) M x_win + d_S over the common points (2-D Procrustes, scale known).
  std::vector<Eigen::Vector2d> ys, xs;
  for (const auto& [cw, cr] : common) {
    for (const auto& [id, s] : cw->points) {
      auto it = cr->points.find(id);
      if (it == cr->points.end()) continue;
      ys.push_back(M * s.head<2>());
      xs.push_back(it->second.head<2>());
    }
  }
  al.common_points = static_cast<int>(xs.size());
  if (xs.empty()) {
    al.message = "no object point in common with the rig estimate";
    return al;
  }
  Eigen::Vector2d my = Eigen::Vector2d::Zero(), mx = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < xs.size(); ++i) {
    my += ys[i];
    mx += xs[i];
  }
  my /= static_cast<double>(xs.size());
  mx /= static_cast<double>(xs.size());
  double sc = 0, ss = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const Eigen::Vector2d a = ys[i] - my, b = xs[i] - mx;
    sc += a.dot(b);
    ss += a.x() * b.y() - a.y() * b.x();
  }
  al.psi = (xs.size() >= 2 && std::hypot(sc, ss) > 0) ? std::atan2(ss, sc) : 0.0;
  al.d_S = mx - Rot2(al.psi) * my;

  // Quality: camera agreement after alignment.
  for (const auto& [cw, cr] : common) {
    const Eigen::Matrix<double, 2, 3> c = cw->P.leftCols<3>() * G3inv;
    const double den = cr->P.leftCols<3>().norm();
    if (den > 0) al.camera_rel_error = std::max(al.camera_rel_error, (c - cr->P.leftCols<3>()).norm() / den);
  }
  al.ok = std::isfinite(al.camera_rel_error) && al.d_P.allFinite() && std::isfinite(al.psi);
  if (!al.ok) al.message = "alignment is not finite";
  return al;
}

PlanarEstimate ApplyAlignment(const PlanarEstimate& w, const RigAlignment& al) {
  PlanarEstimate out = w;
  const Eigen::Matrix2d M = Similarity(al.sigma * std::cos(al.phi), al.sigma * std::sin(al.phi), al.eps);
  Eigen::Matrix3d G3 = Eigen::Matrix3d::Zero();
  G3.topLeftCorner<2, 2>() = M;
  G3(2, 2) = al.sigma;
  const Eigen::Matrix3d G3inv = G3.inverse();
  const Eigen::Matrix2d Rpsi = Rot2(al.psi);
  for (PlanarCamera& c : out.cameras) {
    auto g = al.gamma.find(c.id);
    const double gamma = g != al.gamma.end() ? g->second : 0.0;
    const Eigen::Matrix<double, 2, 3> C = c.P.leftCols<3>() * G3inv;
    const Eigen::Vector2d b = c.P.col(3) - C.leftCols<2>() * al.d_P - C.col(2) * gamma;
    c.P.leftCols<3>() = C;
    c.P.col(3) = b;
    c.rho = c.rho / al.sigma;
    for (auto& [id, s] : c.points) {
      const Eigen::Vector3d gs = G3 * s;
      s.head<2>() = Rpsi * gs.head<2>() + al.d_S;
      s.z() = gs.z() + gamma;
    }
  }
  for (std::size_t f = 0; f < out.angles.size(); ++f) {
    const double a = al.eps * w.angles[f] - al.psi;
    out.angles[f] = std::atan2(std::sin(a), std::cos(a));
    out.t[f] = M * w.t[f] + al.d_P - Rot2(a) * al.d_S;
  }
  return out;
}

void MergeIntoRig(const PlanarEstimate& aligned, RigModel* rig, int max_weight) {
  for (const PlanarCamera& c : aligned.cameras) {
    auto it = rig->cameras.find(c.id);
    if (it == rig->cameras.end()) {
      rig->cameras[c.id] = c;
      rig->camera_weight[c.id] = 1;
      for (const auto& [id, s] : c.points) rig->point_weight[c.id][id] = 1;
      continue;
    }
    PlanarCamera& acc = it->second;
    int& n = rig->camera_weight[c.id];
    const double a = 1.0 / (n + 1);
    acc.P = (1 - a) * acc.P + a * c.P;
    acc.rho = (1 - a) * acc.rho + a * c.rho;
    n = std::min(n + 1, max_weight);
    auto& weights = rig->point_weight[c.id];
    for (const auto& [id, s] : c.points) {
      int& m = weights[id];
      auto p = acc.points.find(id);
      if (p == acc.points.end() || m == 0) {
        acc.points[id] = s;
        m = 1;
      } else {
        const double b = 1.0 / (m + 1);
        p->second = (1 - b) * p->second + b * s;
        m = std::min(m + 1, max_weight);
      }
    }
  }
  ++rig->windows_merged;
}

std::optional<FramePose> PoseFromCameras(const RigModel& rig, const std::vector<std::string>& camera_ids,
                                         const std::vector<sync::PointMap>& observations, int64_t utime) {
  struct Obs {
    const PlanarCamera* cam;
    Eigen::Vector3d s;
    Eigen::Vector2d x;
  };
  std::vector<Obs> obs;
  for (std::size_t k = 0; k < camera_ids.size() && k < observations.size(); ++k) {
    auto it = rig.cameras.find(camera_ids[k]);
    if (it == rig.cameras.end()) continue;
    for (const auto& [id, x] : observations[k]) {
      auto p = it->second.points.find(id);
      if (p != it->second.points.end()) obs.push_back({&it->second, p->second, x});
    }
  }
  if (obs.size() < 3) return std::nullopt;
  // Linear: x - b - C e3 s3 = cos * C[:, 0:2] s_xy + sin * C[:, 0:2] J s_xy + C[:, 0:2] t.
  Eigen::MatrixXd A(2 * obs.size(), 4);
  Eigen::VectorXd y(2 * obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto& C = obs[i].cam->P;
    const Eigen::Vector3d& s = obs[i].s;
    const Eigen::Vector2d u = C.leftCols<2>() * s.head<2>();
    const Eigen::Vector2d v = C.leftCols<2>() * Eigen::Vector2d(-s.y(), s.x());
    A.block<2, 1>(2 * i, 0) = u;
    A.block<2, 1>(2 * i, 1) = v;
    A.block<2, 2>(2 * i, 2) = C.leftCols<2>();
    y.segment<2>(2 * i) = obs[i].x - C.col(3) - C.col(2) * s.z();
  }
  const Eigen::Vector4d z = linalg::SolveLeastSquares(A, y);
  if (!z.allFinite() || std::hypot(z(0), z(1)) < 1e-12) return std::nullopt;
  double angle = std::atan2(z(1), z(0));
  Eigen::Vector2d t = z.tail<2>();
  // Gauss-Newton on (angle, t): residual r = C (R(angle) s + (t, 0)) + b - x.
  Eigen::VectorXd r(2 * obs.size());
  Eigen::MatrixXd Jm(2 * obs.size(), 3);
  for (int iter = 0; iter < 5; ++iter) {
    const double c = std::cos(angle), sn = std::sin(angle);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& C = obs[i].cam->P;
      const Eigen::Vector3d& s = obs[i].s;
      const Eigen::Vector3d X(c * s.x() - sn * s.y() + t.x(), sn * s.x() + c * s.y() + t.y(), s.z());
      const Eigen::Vector3d dX(-sn * s.x() - c * s.y(), c * s.x() - sn * s.y(), 0);
      r.segment<2>(2 * i) = C.leftCols<3>() * X + C.col(3) - obs[i].x;
      Jm.block<2, 1>(2 * i, 0) = C.leftCols<3>() * dX;
      Jm.block<2, 2>(2 * i, 1) = C.leftCols<2>();
    }
    if (iter == 4) break;
    const Eigen::Vector3d step = linalg::SolveLeastSquares(Jm, -r);
    if (!step.allFinite()) return std::nullopt;
    angle += step(0);
    t += step.tail<2>();
    if (step.norm() < 1e-12) {
      // Recompute the residual at the final point below.
      const double c2 = std::cos(angle), s2 = std::sin(angle);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        const auto& C = obs[i].cam->P;
        const Eigen::Vector3d& s = obs[i].s;
        const Eigen::Vector3d X(c2 * s.x() - s2 * s.y() + t.x(), s2 * s.x() + c2 * s.y() + t.y(), s.z());
        r.segment<2>(2 * i) = C.leftCols<3>() * X + C.col(3) - obs[i].x;
      }
      break;
    }
  }
  FramePose pose;
  pose.utime = utime;
  pose.angle = std::atan2(std::sin(angle), std::cos(angle));
  pose.t = t;
  pose.num_points = static_cast<int>(obs.size());
  pose.rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(obs.size()));
  return pose;
}

}  // namespace rigrecon::reconstruct
