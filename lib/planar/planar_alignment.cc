#include "planar/planar_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <Eigen/Core>
#include <Eigen/LU>  // 2x2 / 3x3 inverse() and determinant() only

#include "linalg/linalg.h"

namespace rigrecon::planar {
namespace {

const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

int Sign(double v) { return v < 0.0 ? -1 : 1; }

struct PointPair {
  int camera = 0;  // index in the estimate
  Eigen::Vector3d est, ref;
};

// Index of the same id in `ids`, or -1.
int FindId(const std::vector<std::string>& ids, const std::string& id) {
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) return static_cast<int>(i);
  return -1;
}

// Point pairs (estimate camera k, point id) <-> reference (same camera id, same point id; with `any_camera`, a
// reference camera without the id is searched in every reference camera).
std::vector<PointPair> MatchPoints(const PlanarMotionSolution& est, const PlanarMotionSolution& ref,
                                   bool any_camera) {
  std::vector<PointPair> pairs;
  for (std::size_t k = 0; k < est.cameras.size(); ++k) {
    const PlanarCameraSolution& ce = est.cameras[k];
    const PlanarCameraSolution* cr = ref.FindCamera(ce.id);
    for (std::size_t n = 0; n < ce.point_ids.size(); ++n) {
      const Eigen::Vector3d pe = ce.points.col(static_cast<Eigen::Index>(n));
      const int i = cr != nullptr ? FindId(cr->point_ids, ce.point_ids[n]) : -1;
      if (i >= 0) {
        pairs.push_back({static_cast<int>(k), pe, cr->points.col(i)});
        continue;
      }
      if (!any_camera) continue;
      for (const auto& c : ref.cameras) {
        const int j = FindId(c.point_ids, ce.point_ids[n]);
        if (j >= 0) {
          pairs.push_back({static_cast<int>(k), pe, c.points.col(j)});
          break;
        }
      }
    }
  }
  return pairs;
}

// Per-camera mirror eps_k and axis shift beta_k given the global scale sig (A.9).
void PerCameraAxisGauge(const PlanarMotionSolution& est, const PlanarMotionSolution& ref,
                        const std::vector<PointPair>& pairs, double sig, PlanarGauge* g) {
  const std::size_t K = est.cameras.size();
  g->eps_k.assign(K, 1);
  g->beta_k.assign(K, 0.0);
  for (std::size_t k = 0; k < K; ++k) {
    const PlanarCameraSolution& ce = est.cameras[k];
    const PlanarCameraSolution* cr = ref.FindCamera(ce.id);
    double zs = 0.0, zg = 0.0, ze = 0.0;
    int count = 0;
    for (const auto& p : pairs)
      if (p.camera == static_cast<int>(k)) {
        zg += p.ref.z();
        ze += p.est.z();
        ++count;
      }
    if (count > 0) {
      zg /= count;
      ze /= count;
      for (const auto& p : pairs)
        if (p.camera == static_cast<int>(k)) zs += (p.ref.z() - zg) * (p.est.z() - ze);
    }
    const double wz = cr != nullptr ? cr->P.col(2).dot(ce.P.col(2)) : 0.0;
    const double wscale = cr != nullptr ? cr->P.col(2).norm() * ce.P.col(2).norm() : 0.0;
    if (std::abs(wz) > 1e-9 * wscale && wscale > 0.0) {
      g->eps_k[k] = Sign(wz);
    } else {
      g->eps_k[k] = Sign(zs);
    }
    if (count > 0) g->beta_k[k] = zg - sig * g->eps_k[k] * ze;
  }
}

PlanarErrors Score(const PlanarMotionSolution& al, const PlanarMotionSolution& gt,
                   const std::vector<std::pair<int, int>>& frames) {
  PlanarErrors e;
  e.valid = true;
  double a2 = 0.0, t2 = 0.0, tspread = 0.0;
  Eigen::Vector2d tmean = Eigen::Vector2d::Zero();
  for (const auto& [fe, fg] : frames) tmean += gt.t.col(fg);
  tmean /= static_cast<double>(frames.size());
  for (const auto& [fe, fg] : frames) {
    const double da = std::abs(Wrap(al.angle[fe] - gt.angle[fg]));
    e.angle_max_rad = std::max(e.angle_max_rad, da);
    a2 += da * da;
    t2 += (al.t.col(fe) - gt.t.col(fg)).squaredNorm();
    tspread += (gt.t.col(fg) - tmean).squaredNorm();
  }
  e.num_frames = static_cast<int>(frames.size());
  e.angle_rms_rad = std::sqrt(a2 / e.num_frames);
  e.t_rel = tspread > 0 ? std::sqrt(t2 / tspread) : std::sqrt(t2 / e.num_frames);
  const std::vector<PointPair> pairs = MatchPoints(al, gt, true);
  Eigen::Vector3d pmean = Eigen::Vector3d::Zero();
  for (const auto& p : pairs) pmean += p.ref;
  pmean /= std::max<double>(1.0, static_cast<double>(pairs.size()));
  double p2 = 0.0, pspread = 0.0;
  for (const auto& p : pairs) {
    p2 += (p.est - p.ref).squaredNorm();
    pspread += (p.ref - pmean).squaredNorm();
  }
  e.num_points = static_cast<int>(pairs.size());
  e.points_rel = pspread > 0 ? std::sqrt(p2 / pspread) : std::sqrt(p2);
  const double spread = pairs.empty() ? 1.0 : std::sqrt(pspread / pairs.size());
  for (const auto& c : al.cameras) {
    const PlanarCameraSolution* cg = gt.FindCamera(c.id);
    if (cg == nullptr) continue;
    ++e.num_cameras;
    const Eigen::Matrix<double, 2, 3> Cg = cg->P.leftCols<3>();
    e.camera_rel = std::max(e.camera_rel, (Cg - c.P.leftCols<3>()).norm() / Cg.norm());
    const double c2 = linalg::JacobiSvd(Cg).singular_values[0];
    e.camera_translation_rel =
        std::max(e.camera_translation_rel, (cg->P.col(3) - c.P.col(3)).norm() / (c2 * spread));
  }
  return e;
}

}  // namespace

double PlanarGauge::Scale() const { return std::hypot(A_S(0, 0), A_S(1, 0)); }

void ApplyGauge(const PlanarGauge& g, PlanarMotionSolution* s) {
  const double sig = g.Scale();
  const Eigen::Matrix2d A_P = PlanarRotation(g.phi) * g.A_S;
  for (Eigen::Index f = 0; f < s->angle.size(); ++f) {
    const double a = Wrap(g.phi + g.eps * s->angle[f]);
    s->angle[f] = a;
    s->t.col(f) = A_P * s->t.col(f) + g.d_P - PlanarRotation(a) * g.d_S;
  }
  const Eigen::Matrix2d A_P_inv = A_P.inverse();
  for (std::size_t k = 0; k < s->cameras.size(); ++k) {
    PlanarCameraSolution& c = s->cameras[k];
    const int ek = k < g.eps_k.size() ? g.eps_k[k] : 1;
    const double bk = k < g.beta_k.size() ? g.beta_k[k] : 0.0;
    for (Eigen::Index n = 0; n < c.points.cols(); ++n) {
      c.points.col(n).head<2>() = g.A_S * c.points.col(n).head<2>() + g.d_S;
      c.points(2, n) = sig * ek * c.points(2, n) + bk;
    }
    Eigen::Matrix3d G3inv = Eigen::Matrix3d::Zero();
    G3inv.topLeftCorner<2, 2>() = A_P_inv;
    G3inv(2, 2) = 1.0 / (sig * ek);
    const Eigen::Matrix<double, 2, 3> Cn = c.P.leftCols<3>() * G3inv;
    c.P.col(3) -= Cn * Eigen::Vector3d(g.d_P.x(), g.d_P.y(), bk);
    c.P.leftCols<3>() = Cn;
    c.rho /= sig;
    if (c.perspective) {
      // X' = G3 X + (d_P, beta_k). Proper (eps = eps_k = 1, A_P = sig Rz): X_c' = sig X_c = R Rz^T (X' - d) + sig t
      // images the same. A mirror has no perspective counterpart (points would go behind the camera): dropped.
      Eigen::Matrix4d& T = c.perspective->T_camera_rig;
      if (g.eps * ek > 0 && sig > 0.0) {
        Eigen::Matrix3d Rz = Eigen::Matrix3d::Identity();
        Rz.topLeftCorner<2, 2>() = A_P / sig;
        const Eigen::Matrix3d R = T.topLeftCorner<3, 3>() * Rz.transpose();
        const Eigen::Vector3d t = sig * T.topRightCorner<3, 1>() - R * Eigen::Vector3d(g.d_P.x(), g.d_P.y(), bk);
        T.topLeftCorner<3, 3>() = R;
        T.topRightCorner<3, 1>() = t;
      } else {
        c.perspective.reset();
      }
    }
  }
}

PlanarMotionSolution ToAxisFrame(const PlanarMotionSolution& s) {
  PlanarMotionSolution out = s;
  Eigen::Matrix3d U;  // axis-frame coordinates = U * world
  U << s.plane_basis.transpose(), s.axis.transpose();
  for (auto& c : out.cameras) {
    c.points = U * c.points;
    c.P.leftCols<3>() = c.P.leftCols<3>() * U.transpose();
    if (c.perspective) c.perspective->T_camera_rig.topLeftCorner<3, 3>() *= U.transpose();
  }
  out.axis = Eigen::Vector3d::UnitZ();
  out.plane_basis << 1, 0, 0, 1, 0, 0;
  return out;
}

PlanarErrors EvaluatePlanarSolution(const PlanarMotionSolution& estimate_in, const PlanarMotionSolution& truth_in,
                                    PlanarMotionSolution* aligned) {
  PlanarErrors best;
  best.message = "nothing to compare";
  const PlanarMotionSolution est = ToAxisFrame(estimate_in), gt = ToAxisFrame(truth_in);
  std::map<int64_t, int> gt_frame;
  for (std::size_t f = 0; f < gt.utimes.size(); ++f) gt_frame[gt.utimes[f]] = static_cast<int>(f);
  std::vector<std::pair<int, int>> frames;
  for (std::size_t f = 0; f < est.utimes.size(); ++f) {
    const auto it = gt_frame.find(est.utimes[f]);
    if (it != gt_frame.end()) frames.emplace_back(static_cast<int>(f), it->second);
  }
  const std::vector<PointPair> pairs = MatchPoints(est, gt, true);
  if (frames.empty() || pairs.size() < 2) {
    best.message = "fewer than 1 common frame or 2 common points between result and truth";
    return best;
  }
  double best_total = std::numeric_limits<double>::infinity();
  for (int eps : {1, -1}) {
    const Eigen::Matrix2d D = Eigen::Vector2d(1.0, eps).asDiagonal();
    double ss = 0.0, cc = 0.0;
    for (const auto& [fe, fg] : frames) {
      ss += std::sin(gt.angle[fg] - eps * est.angle[fe]);
      cc += std::cos(gt.angle[fg] - eps * est.angle[fe]);
    }
    const double phi = std::atan2(ss, cc);
    const Eigen::Matrix2d Rphi = PlanarRotation(phi);
    const Eigen::Index rows = 2 * static_cast<Eigen::Index>(pairs.size() + frames.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, 6);
    Eigen::VectorXd b(rows);
    Eigen::Index r = 0;
    for (const auto& p : pairs) {
      const Eigen::Vector2d x = D * p.est.head<2>();
      A.block<2, 1>(r, 0) = x;
      A.block<2, 1>(r, 1) = kJ * x;
      A.block<2, 2>(r, 2) = Eigen::Matrix2d::Identity();
      b.segment<2>(r) = p.ref.head<2>();
      r += 2;
    }
    for (const auto& [fe, fg] : frames) {
      const Eigen::Vector2d x = D * est.t.col(fe);
      A.block<2, 1>(r, 0) = Rphi * x;
      A.block<2, 1>(r, 1) = Rphi * kJ * x;
      A.block<2, 2>(r, 2) = -PlanarRotation(gt.angle[fg]);
      A.block<2, 2>(r, 4) = Eigen::Matrix2d::Identity();
      b.segment<2>(r) = gt.t.col(fg);
      r += 2;
    }
    const Eigen::VectorXd x = linalg::SolveLeastSquares(A, b);
    PlanarGauge g;
    g.eps = eps;
    g.phi = phi;
    g.A_S = (x[0] * Eigen::Matrix2d::Identity() + x[1] * kJ) * D;
    g.d_S = x.segment<2>(2);
    g.d_P = x.segment<2>(4);
    const double sig = g.Scale();
    if (!(sig > 0.0) || !std::isfinite(sig)) continue;
    PerCameraAxisGauge(est, gt, pairs, sig, &g);
    PlanarMotionSolution al = est;
    ApplyGauge(g, &al);
    PlanarErrors e = Score(al, gt, frames);
    e.eps = eps;
    e.scale = sig;
    const double total = e.angle_max_rad + e.t_rel + e.points_rel + e.camera_rel;
    if (total < best_total) {
      best_total = total;
      best = e;
      if (aligned != nullptr) *aligned = al;
    }
  }
  return best;
}

namespace {

// Step (3) of AlignToReference, and the gauge: psi, d_S from s_ref ~ R(psi) M s_win + d_S over the common
// points (2-D Procrustes, scale known); then A_S = R(psi) M, phi_gauge = -psi (so A_P = M), d_P, beta_k, eps_k = +1.
bool ObjectGauge(const PlanarMotionSolution& w,
                 const std::vector<std::pair<std::size_t, const PlanarCameraSolution*>>& common,
                 const Eigen::Matrix2d& M, int eps, const Eigen::Vector2d& d_P, const Eigen::VectorXd& beta,
                 PlanarAlignment* al) {
  std::vector<Eigen::Vector2d> ys, xs;
  for (const auto& [k, cr] : common) {
    const PlanarCameraSolution& cw = w.cameras[k];
    for (std::size_t n = 0; n < cw.point_ids.size(); ++n) {
      const std::optional<Eigen::Vector3d> sr = cr->FindPoint(cw.point_ids[n]);
      if (!sr) continue;
      ys.push_back(M * cw.points.col(static_cast<Eigen::Index>(n)).head<2>());
      xs.push_back(sr->head<2>());
    }
  }
  al->common_points = static_cast<int>(xs.size());
  if (xs.empty()) {
    al->message = "no object point in common with the rig estimate";
    return false;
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
  const double psi = (xs.size() >= 2 && std::hypot(sc, ss) > 0) ? std::atan2(ss, sc) : 0.0;
  PlanarGauge& g = al->gauge;
  g.eps = eps;
  g.phi = -psi;
  g.A_S = PlanarRotation(psi) * M;
  g.d_S = mx - PlanarRotation(psi) * my;
  g.d_P = d_P;
  g.eps_k.assign(w.cameras.size(), 1);
  g.beta_k.assign(beta.data(), beta.data() + beta.size());
  if (!std::isfinite(psi) || !d_P.allFinite() || !beta.allFinite()) {
    al->message = "alignment is not finite";
    return false;
  }
  return true;
}

// AlignToReference for perspective cameras (docs/math.md §D.3): the gauge is a proper similarity, so camera k's
// pose maps as R' = R Rz(phi)^T, C' = (sig Rz(phi) C_xy + d_P, sig C_z + beta_k). (1) phi: the rotation about e3
// closest to sum_k R_ref,k^T R_win,k; (2) sig, d_P from the planar camera centres (linear LS, 2 equations per
// common camera; with one common camera sig from its object points' planar spread), beta_k = z_ref - sig z_win of
// each centre; (3) as AlignToReference.
PlanarAlignment AlignPerspectiveToReference(
    const PlanarMotionSolution& w, const std::vector<std::pair<std::size_t, const PlanarCameraSolution*>>& common) {
  PlanarAlignment al;
  al.common_cameras = static_cast<int>(common.size());
  auto rotation = [](const PlanarCameraSolution& c) -> Eigen::Matrix3d {
    return c.perspective->T_camera_rig.topLeftCorner<3, 3>();
  };
  auto centre = [&](const PlanarCameraSolution& c) -> Eigen::Vector3d {
    return -rotation(c).transpose() * c.perspective->T_camera_rig.topRightCorner<3, 1>();
  };
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (const auto& [k, cr] : common) S += rotation(*cr).transpose() * rotation(w.cameras[k]);
  const double phi = std::atan2(S(1, 0) - S(0, 1), S(0, 0) + S(1, 1));
  const Eigen::Matrix2d R = PlanarRotation(phi);
  double sigma = 0.0;
  Eigen::Vector2d d_P = Eigen::Vector2d::Zero();
  if (common.size() >= 2) {
    Eigen::MatrixXd A(2 * common.size(), 3);
    Eigen::VectorXd y(2 * common.size());
    for (std::size_t i = 0; i < common.size(); ++i) {
      const auto r = static_cast<Eigen::Index>(2 * i);
      A.block<2, 1>(r, 0) = R * centre(w.cameras[common[i].first]).head<2>();
      A.block<2, 2>(r, 1).setIdentity();
      y.segment<2>(r) = centre(*common[i].second).head<2>();
    }
    const Eigen::Vector3d x = linalg::SolveLeastSquares(A, y);
    sigma = x(0);
    d_P = x.tail<2>();
  } else {
    const PlanarCameraSolution& cw = w.cameras[common[0].first];
    std::vector<Eigen::Vector2d> a, b;
    for (std::size_t n = 0; n < cw.point_ids.size(); ++n)
      if (const std::optional<Eigen::Vector3d> sr = common[0].second->FindPoint(cw.point_ids[n])) {
        a.push_back(cw.points.col(static_cast<Eigen::Index>(n)).head<2>());
        b.push_back(sr->head<2>());
      }
    Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < a.size(); ++i) {
      ma += a[i] / static_cast<double>(a.size());
      mb += b[i] / static_cast<double>(a.size());
    }
    double sa = 0, sb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      sa += (a[i] - ma).squaredNorm();
      sb += (b[i] - mb).squaredNorm();
    }
    sigma = sa > 0 ? std::sqrt(sb / sa) : 0.0;
    d_P = centre(*common[0].second).head<2>() - sigma * R * centre(cw).head<2>();
  }
  if (!(sigma > 1e-12) || !std::isfinite(sigma)) {
    al.message = "degenerate camera placement (scale " + std::to_string(sigma) + ")";
    return al;
  }
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(w.cameras.size()));
  for (const auto& [k, cr] : common)
    beta(static_cast<Eigen::Index>(k)) = centre(*cr).z() - sigma * centre(w.cameras[k]).z();
  if (!ObjectGauge(w, common, sigma * R, 1, d_P, beta, &al)) return al;
  // Quality: per common camera the larger of its rotation difference (rad) and its centre's distance relative to
  // the reference centre's distance from the rig origin, after alignment.
  Eigen::Matrix3d Rz = Eigen::Matrix3d::Identity();
  Rz.topLeftCorner<2, 2>() = R;
  for (const auto& [k, cr] : common) {
    const Eigen::Matrix3d dR = rotation(*cr).transpose() * rotation(w.cameras[k]) * Rz.transpose();
    const Eigen::Vector3d v(dR(2, 1) - dR(1, 2), dR(0, 2) - dR(2, 0), dR(1, 0) - dR(0, 1));  // 2 sin(angle) axis
    const double angle = std::atan2(0.5 * v.norm(), 0.5 * (dR.trace() - 1.0));  // accurate near 0 (acos is not)
    Eigen::Vector3d c = centre(w.cameras[k]);
    c.head<2>() = sigma * R * c.head<2>() + d_P;
    c.z() = sigma * c.z() + beta(static_cast<Eigen::Index>(k));
    const double den = centre(*cr).norm();
    al.camera_rel_error = std::max({al.camera_rel_error, angle, den > 0 ? (c - centre(*cr)).norm() / den : 0.0});
  }
  al.ok = std::isfinite(al.camera_rel_error);
  if (!al.ok) al.message = "alignment is not finite";
  return al;
}

}  // namespace

PlanarAlignment AlignToReference(const PlanarMotionSolution& w,
                                 const std::map<std::string, PlanarCameraSolution>& reference) {
  PlanarAlignment al;
  // (1) p, q, eps from Pi_win = Pi_ref M over the common cameras (4 equations each), M = (p I + q J) diag(1, eps).
  std::vector<std::pair<std::size_t, const PlanarCameraSolution*>> common;  // (window camera index, reference)
  for (std::size_t k = 0; k < w.cameras.size(); ++k) {
    auto it = reference.find(w.cameras[k].id);
    if (it != reference.end()) common.push_back({k, &it->second});
  }
  al.common_cameras = static_cast<int>(common.size());
  if (common.empty()) {
    al.message = "no camera in common with the rig estimate";
    return al;
  }
  // Perspective cameras (docs/math.md §D.3) on both sides: steps (1) and (2) from the camera poses.
  bool perspective = true;
  for (const auto& [k, cr] : common) perspective = perspective && cr->perspective && w.cameras[k].perspective;
  if (perspective) return AlignPerspectiveToReference(w, common);
  double best = std::numeric_limits<double>::infinity(), sigma = 0.0, phi = 0.0;
  int eps = 1;
  for (int e : {1, -1}) {
    const Eigen::Matrix2d D = Eigen::Vector2d(1.0, e).asDiagonal();
    Eigen::MatrixXd A(4 * common.size(), 2);
    Eigen::VectorXd y(4 * common.size());
    for (std::size_t i = 0; i < common.size(); ++i) {
      const Eigen::Matrix2d pr = common[i].second->P.leftCols<2>();
      const Eigen::Matrix2d pw = w.cameras[common[i].first].P.leftCols<2>();
      const Eigen::Matrix2d a1 = pr * D, a2 = pr * kJ * D;
      A.block(4 * i, 0, 4, 1) = a1.reshaped();
      A.block(4 * i, 1, 4, 1) = a2.reshaped();
      y.segment<4>(4 * i) = pw.reshaped();
    }
    const Eigen::Vector2d pq = linalg::SolveLeastSquares(A, y);
    Eigen::VectorXd residual = y;
    residual.noalias() -= A * pq;
    const double res = residual.norm();
    if (std::isfinite(res) && res < best) {
      best = res;
      eps = e;
      sigma = pq.norm();
      phi = std::atan2(pq.y(), pq.x());
    }
  }
  if (!(sigma > 1e-12) || !std::isfinite(sigma)) {
    al.message = "degenerate camera planar parts (scale " + std::to_string(sigma) + ")";
    return al;
  }
  const Eigen::Matrix2d M = sigma * PlanarRotation(phi) * Eigen::Vector2d(1.0, eps).asDiagonal();
  Eigen::Matrix3d G3 = Eigen::Matrix3d::Zero();
  G3.topLeftCorner<2, 2>() = M;
  G3(2, 2) = sigma;

  // (2) d_P (2) and beta_k (one per window camera) from
  //     b_win - b_ref = C_ref[:, 0:2] d_P + C_ref[:, 2] beta_k      (2 per common camera, px)
  //     rho_k (z_ref - sig z_win) = rho_k beta_k                     (1 per common point, px)
  const auto K = static_cast<Eigen::Index>(w.cameras.size());
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  for (const auto& [k, cr] : common) {
    const PlanarCameraSolution& cw = w.cameras[k];
    const Eigen::Index g = 2 + static_cast<Eigen::Index>(k);
    for (int r = 0; r < 2; ++r) {
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
      row(0) = cr->P(r, 0);
      row(1) = cr->P(r, 1);
      row(g) = cr->P(r, 2);
      rows.push_back(row);
      rhs.push_back(cw.P(r, 3) - cr->P(r, 3));
    }
    const double rho = cr->rho > 0 ? cr->rho : 1.0;
    for (std::size_t n = 0; n < cw.point_ids.size(); ++n) {
      const std::optional<Eigen::Vector3d> sr = cr->FindPoint(cw.point_ids[n]);
      if (!sr) continue;
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
      row(g) = rho;
      rows.push_back(row);
      rhs.push_back(rho * (sr->z() - sigma * cw.points(2, static_cast<Eigen::Index>(n))));
    }
  }
  // A tiny ridge on beta keeps cameras without constraints at beta = 0 (e.g. a new camera).
  for (Eigen::Index k = 0; k < K; ++k) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(2 + K);
    row(2 + k) = 1e-6;
    rows.push_back(row);
    rhs.push_back(0);
  }
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows.size()), 2 + K);
  Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) = rows[i];
    y(static_cast<Eigen::Index>(i)) = rhs[i];
  }
  const Eigen::VectorXd x = linalg::SolveLeastSquares(A, y);

  // (3) psi, d_S and the gauge (ObjectGauge).
  if (!ObjectGauge(w, common, M, eps, x.head<2>(), x.tail(K), &al)) return al;

  // Quality: camera agreement after alignment.
  const Eigen::Matrix3d G3inv = G3.inverse();
  for (const auto& [k, cr] : common) {
    const Eigen::Matrix<double, 2, 3> c = w.cameras[k].P.leftCols<3>() * G3inv;
    const double den = cr->P.leftCols<3>().norm();
    if (den > 0) al.camera_rel_error = std::max(al.camera_rel_error, (c - cr->P.leftCols<3>()).norm() / den);
  }
  al.ok = std::isfinite(al.camera_rel_error);
  if (!al.ok) al.message = "alignment is not finite";
  return al;
}

}  // namespace rigrecon::planar
