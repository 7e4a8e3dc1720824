#include "planar/planar_eval.h"

#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Core>
#include <Eigen/LU>  // 2x2 inverse() / determinant() only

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

const PlanarCameraSolution* FindCamera(const PlanarMotionSolution& s, const std::string& id) {
  for (const auto& c : s.cameras)
    if (c.id == id) return &c;
  return nullptr;
}

// Point pairs (estimate camera k, point id) <-> reference (same camera id, same point id; with `any_camera`, a
// reference camera without the id is searched in every reference camera).
std::vector<PointPair> MatchPoints(const PlanarMotionSolution& est, const PlanarMotionSolution& ref,
                                   bool any_camera) {
  std::vector<PointPair> pairs;
  for (std::size_t k = 0; k < est.cameras.size(); ++k) {
    const PlanarCameraSolution& ce = est.cameras[k];
    const PlanarCameraSolution* cr = FindCamera(ref, ce.id);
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
    const PlanarCameraSolution* cr = FindCamera(ref, ce.id);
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
    const PlanarCameraSolution* cg = FindCamera(gt, c.id);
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
  }
}

PlanarMotionSolution ToAxisFrame(const PlanarMotionSolution& s) {
  PlanarMotionSolution out = s;
  Eigen::Matrix3d U;  // axis-frame coordinates = U * world
  U << s.plane_basis.transpose(), s.axis.transpose();
  for (auto& c : out.cameras) {
    c.points = U * c.points;
    c.P.leftCols<3>() = c.P.leftCols<3>() * U.transpose();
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

bool AlignToPrevious(const PlanarMotionSolution& previous, PlanarMotionSolution* next, std::string* message,
                     PlanarGauge* gauge_out) {
  auto fail = [&](const char* why) {
    if (message != nullptr) *message = why;
    return false;
  };
  // World linear map from the shared static cameras: C_prev[:, :2] = C_next[:, :2] A_P^-1.
  Eigen::Matrix2d CtC = Eigen::Matrix2d::Zero(), CtD = Eigen::Matrix2d::Zero();
  int shared_cameras = 0;
  for (const auto& cn : next->cameras) {
    const PlanarCameraSolution* cp = FindCamera(previous, cn.id);
    if (cp == nullptr) continue;
    const Eigen::Matrix2d Cn = cn.P.leftCols<2>(), Cp = cp->P.leftCols<2>();
    CtC += Cn.transpose() * Cn;
    CtD += Cn.transpose() * Cp;
    ++shared_cameras;
  }
  if (shared_cameras == 0) return fail("no camera shared with the previous solution");
  const Eigen::VectorXd csv = linalg::JacobiSvd(CtC).singular_values;
  if (!(csv[1] > 1e-12 * csv[0]))
    return fail("the shared cameras do not fix the planar frame (all view along the motion plane)");
  const Eigen::Matrix2d A_P_general = (CtC.inverse() * CtD).inverse();
  const int eps = Sign(A_P_general.determinant());
  const Eigen::Matrix2d D = Eigen::Vector2d(1.0, eps).asDiagonal();

  // Object similarity from the shared points: A_S sigma_next + d_S = sigma_prev.
  const std::vector<PointPair> pairs = MatchPoints(*next, previous, false);
  if (pairs.size() < 2) return fail("fewer than 2 points shared with the previous solution");
  Eigen::MatrixXd A(2 * pairs.size(), 4);
  Eigen::VectorXd b(2 * pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Eigen::Vector2d x = D * pairs[i].est.head<2>();
    A.block<2, 1>(2 * i, 0) = x;
    A.block<2, 1>(2 * i, 1) = kJ * x;
    A.block<2, 2>(2 * i, 2) = Eigen::Matrix2d::Identity();
    b.segment<2>(2 * i) = pairs[i].ref.head<2>();
  }
  int rank = 0;
  const Eigen::Vector4d x = linalg::SolveLeastSquares(A, b, &rank);
  if (rank < 4) return fail("the shared points coincide in the plane");
  PlanarGauge g;
  g.eps = eps;
  g.A_S = (x[0] * Eigen::Matrix2d::Identity() + x[1] * kJ) * D;
  g.d_S = x.segment<2>(2);
  const double sig = g.Scale();
  if (!(sig > 0.0) || !std::isfinite(sig)) return fail("degenerate scale");
  const Eigen::Matrix2d Rm = A_P_general * g.A_S.inverse();  // ~ R(phi)
  g.phi = std::atan2(Rm(1, 0) - Rm(0, 1), Rm(0, 0) + Rm(1, 1));
  PerCameraAxisGauge(*next, previous, pairs, sig, &g);
  // d_P from the shared cameras' translations: C' (d_P, beta_k) = b_next - b_prev.
  const Eigen::Matrix2d A_P_inv = (PlanarRotation(g.phi) * g.A_S).inverse();
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < next->cameras.size(); ++k) {
    const PlanarCameraSolution& cn = next->cameras[k];
    const PlanarCameraSolution* cp = FindCamera(previous, cn.id);
    if (cp == nullptr) continue;
    const Eigen::Matrix2d Cp2 = cn.P.leftCols<2>() * A_P_inv;
    const Eigen::Vector2d cz = cn.P.col(2) / (sig * g.eps_k[k]);
    const Eigen::Vector2d r = cn.P.col(3) - cp->P.col(3) - cz * g.beta_k[k];
    N += Cp2.transpose() * Cp2;
    rhs += Cp2.transpose() * r;
  }
  g.d_P = N.inverse() * rhs;
  ApplyGauge(g, next);
  if (gauge_out != nullptr) *gauge_out = g;
  if (message != nullptr) message->clear();
  return true;
}

}  // namespace rigrecon::planar
