#include "planar/perspective_tag_start.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace rigrecon::planar {

bool ParseTagCorner(const std::string& id, std::string* tag, int* corner) {
  const auto colon = id.rfind(':');
  if (colon == std::string::npos || colon + 2 != id.size() || colon == 0) return false;
  const char c = id[colon + 1];
  if (c < '0' || c > '3') return false;
  *tag = id.substr(0, colon);
  *corner = c - '0';
  return true;
}

bool SquarePose(const std::array<Eigen::Vector2d, 4>& x, double half, Eigen::Matrix3d* R, Eigen::Vector3d* p) {
  static constexpr double kModel[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  Eigen::Matrix<double, 8, 9> A;
  for (int i = 0; i < 4; ++i) {
    const double X = kModel[i][0], Y = kModel[i][1], u = x[static_cast<std::size_t>(i)].x(),
                 v = x[static_cast<std::size_t>(i)].y();
    A.row(2 * i) << X, Y, 1, 0, 0, 0, -u * X, -u * Y, -u;
    A.row(2 * i + 1) << 0, 0, 0, X, Y, 1, -v * X, -v * Y, -v;
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 8, 9>> svd(A, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const double n1 = H.col(0).norm(), n2 = H.col(1).norm();
  if (!(n1 > 0.0 && n2 > 0.0) || !H.allFinite()) return false;
  double lambda = 2.0 / (n1 + n2);
  if (H(2, 2) * lambda < 0.0) lambda = -lambda;
  Eigen::Matrix3d M;
  M.col(0) = lambda * H.col(0);
  M.col(1) = lambda * H.col(1);
  M.col(2) = M.col(0).cross(M.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> polar(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  *R = polar.matrixU() * polar.matrixV().transpose();
  if (R->determinant() < 0.0) return false;
  *p = lambda * half * H.col(2);
  if (!R->allFinite() || !p->allFinite() || !(p->z() > 0.0)) return false;
  // Gauss-Newton on the 8 image residuals (the ML pose for isotropic corner noise; the homography's pose is not):
  // X = R Exp(w) m + p, r = X[0:2] / X[2] - x, dX/dw = -R [m]x, dX/dp = I. A step is kept only when it lowers the
  // cost (else the pose so far is returned).
  const auto cost = [&](const Eigen::Matrix3d& Rc, const Eigen::Vector3d& pc, Eigen::Matrix<double, 6, 6>* JtJ,
                        Eigen::Matrix<double, 6, 1>* Jtr) {
    double c = 0.0;
    if (JtJ != nullptr) {
      JtJ->setZero();
      Jtr->setZero();
    }
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d m(half * kModel[i][0], half * kModel[i][1], 0.0);
      const Eigen::Vector3d X = Rc * m + pc;
      if (!(X.z() > 0.0)) return std::numeric_limits<double>::infinity();
      const double iz = 1.0 / X.z();
      const Eigen::Vector2d r = Eigen::Vector2d(X.x() * iz, X.y() * iz) - x[static_cast<std::size_t>(i)];
      c += r.squaredNorm();
      if (JtJ == nullptr) continue;
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << iz, 0.0, -X.x() * iz * iz, 0.0, iz, -X.y() * iz * iz;
      Eigen::Matrix3d mx;
      mx << 0.0, -m.z(), m.y(), m.z(), 0.0, -m.x(), -m.y(), m.x(), 0.0;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -dpi * Rc * mx;
      J.rightCols<3>() = dpi;
      *JtJ += J.transpose() * J;
      *Jtr += J.transpose() * r;
    }
    return c;
  };
  Eigen::Matrix<double, 6, 6> JtJ;
  Eigen::Matrix<double, 6, 1> Jtr;
  double c0 = cost(*R, *p, &JtJ, &Jtr);
  for (int iter = 0; iter < 8 && std::isfinite(c0) && c0 > 0.0; ++iter) {
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-14)) break;
    const Eigen::Matrix<double, 6, 1> d = -ldlt.solve(Jtr);
    if (!d.allFinite()) break;
    const Eigen::Vector3d w = d.head<3>();
    const double th = w.norm();
    const Eigen::Matrix3d Rn =
        th > 0.0 ? Eigen::Matrix3d(*R * Eigen::AngleAxisd(th, w / th).toRotationMatrix()) : *R;
    const Eigen::Vector3d pn = *p + d.tail<3>();
    const double c1 = cost(Rn, pn, nullptr, nullptr);
    if (!(c1 < c0)) break;
    *R = Rn;
    *p = pn;
    if (c0 - c1 < 1e-12 * c0) break;
    c0 = cost(*R, *p, &JtJ, &Jtr);
  }
  return R->allFinite() && p->allFinite() && p->z() > 0.0;
}

namespace {

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

// Circular mean of angles (rad), optionally weighted.
double CircularMean(const std::vector<double>& a, const std::vector<double>* w = nullptr) {
  double c = 0.0, s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double wi = w != nullptr ? (*w)[i] : 1.0;
    c += wi * std::cos(a[i]);
    s += wi * std::sin(a[i]);
  }
  return std::atan2(s, c);
}

struct TagTrack {
  std::array<Eigen::Index, 4> point{-1, -1, -1, -1};  // index of corner k in the camera's point list
  std::vector<Eigen::Matrix3d> R;                      // F: R_camera_tag
  std::vector<Eigen::Vector3d> p;                      // F: tag centre in the camera frame
  Eigen::Vector3d c = Eigen::Vector3d::Zero();         // the rotation axis in tag coordinates
  std::vector<double> theta;                           // F: in-plane angle of the tag about the camera's axis
  double offset = 0.0;                                 // theta_f (sense-corrected) - alpha_f
};

struct CameraTags {
  std::vector<TagTrack> tags;
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();  // columns b1, b2, n: the camera's planar frame
  double sense = 1.0;                               // +1 / -1: n_k's sign relative to the shared axis
  std::vector<double> weight;                       // T x F (tag-major): robust weight of each tag pose
};

bool Fail(std::string* why, const std::string& message) {
  if (why != nullptr) *why = message;
  return false;
}

}  // namespace

bool TagPoseStart(const PlanarMotionProblem& normalised, double tag_size, PerspectivePlanarSolution* start,
                  std::string* why) {
  const auto& cams = normalised.cameras;
  const Eigen::Index F = static_cast<Eigen::Index>(normalised.utimes.size());
  const std::size_t K = cams.size();
  if (K < 1 || F < 2) return Fail(why, "tag-pose start: needs a camera and two frames");
  const double half = 0.5 * (tag_size > 0.0 ? tag_size : 1.0);
  const auto Fs = static_cast<std::size_t>(F);

  // 1. Per camera and complete tag: the tag's pose in every frame.
  std::vector<CameraTags> ct(K);
  for (std::size_t k = 0; k < K; ++k) {
    std::map<std::string, TagTrack> by_tag;
    for (std::size_t n = 0; n < cams[k].point_ids.size(); ++n) {
      std::string tag;
      int corner = 0;
      if (ParseTagCorner(cams[k].point_ids[n], &tag, &corner))
        by_tag[tag].point[static_cast<std::size_t>(corner)] = static_cast<Eigen::Index>(n);
    }
    const Eigen::MatrixXd& W = cams[k].W;
    for (auto& [name, tr] : by_tag) {
      if (std::find(tr.point.begin(), tr.point.end(), Eigen::Index{-1}) != tr.point.end()) continue;
      tr.R.resize(Fs);
      tr.p.resize(Fs);
      bool ok = true;
      for (Eigen::Index f = 0; f < F && ok; ++f) {
        std::array<Eigen::Vector2d, 4> x;
        for (std::size_t i = 0; i < 4; ++i) x[i] = Eigen::Vector2d(W(f, 2 * tr.point[i]), W(f, 2 * tr.point[i] + 1));
        ok = SquarePose(x, half, &tr.R[static_cast<std::size_t>(f)], &tr.p[static_cast<std::size_t>(f)]);
      }
      if (ok) ct[k].tags.push_back(std::move(tr));
    }
    if (ct[k].tags.empty())
      return Fail(why, "tag-pose start: camera '" + cams[k].id + "' sees no complete tag (4 corners)");
  }

  // 2. Per camera: the axis n (fixed in every tag: R_tag(f)^T n = c_tag) and each tag's angle about it.
  for (std::size_t k = 0; k < K; ++k) {
    auto& tags = ct[k].tags;
    const Eigen::Index T = static_cast<Eigen::Index>(tags.size());
    // Iteratively reweighted (Cauchy weights on |R^T n - c| per tag and frame, scale 1.4826 x their median): a
    // small tag's pose from 4 corners can be far off in some frames (the tilt of a nearly fronto-parallel square
    // is poorly determined; docs/math.md §D.3), and those frames must not pull the axis.
    std::vector<double>& w = ct[k].weight;
    w.assign(static_cast<std::size_t>(T * F), 1.0);
    Eigen::VectorXd v;
    for (int iter = 0; iter < 4; ++iter) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * F * T, 3 + 3 * T);  // [R^T, -I_tag] per tag and frame
      for (Eigen::Index j = 0; j < T; ++j)
        for (Eigen::Index f = 0; f < F; ++f) {
          const Eigen::Index r = 3 * (j * F + f);
          const double sw = std::sqrt(w[static_cast<std::size_t>(j * F + f)]);
          A.block<3, 3>(r, 0) = sw * tags[static_cast<std::size_t>(j)].R[static_cast<std::size_t>(f)].transpose();
          A.block<3, 3>(r, 3 + 3 * j) = -sw * Eigen::Matrix3d::Identity();
        }
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinV);
      v = svd.matrixV().col(svd.matrixV().cols() - 1);
      if (!v.allFinite() || !(v.head<3>().norm() > 1e-12)) break;
      const Eigen::Vector3d nn = v.head<3>().normalized();
      std::vector<double> res(static_cast<std::size_t>(T * F));
      for (Eigen::Index j = 0; j < T; ++j) {
        const Eigen::Vector3d cj = v.segment<3>(3 + 3 * j).normalized();
        for (Eigen::Index f = 0; f < F; ++f)
          res[static_cast<std::size_t>(j * F + f)] =
              (tags[static_cast<std::size_t>(j)].R[static_cast<std::size_t>(f)].transpose() * nn - cj).norm();
      }
      std::vector<double> sorted = res;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
      const double scale = std::max(1.4826 * sorted[sorted.size() / 2], 1e-9);
      for (std::size_t i = 0; i < res.size(); ++i) w[i] = 1.0 / (1.0 + std::pow(res[i] / (2.385 * scale), 2));
    }
    Eigen::Vector3d n = v.head<3>();
    if (!(n.norm() > 1e-12) || !v.allFinite()) return Fail(why, "tag-pose start: no rotation axis");
    n.normalize();
    Eigen::Vector3d b1 = n.unitOrthogonal();
    Eigen::Vector3d b2 = n.cross(b1);
    ct[k].G.col(0) = b1;
    ct[k].G.col(1) = b2;
    ct[k].G.col(2) = n;
    for (Eigen::Index j = 0; j < T; ++j) {
      TagTrack& tr = tags[static_cast<std::size_t>(j)];
      tr.c = v.segment<3>(3 + 3 * j).normalized();
      const Eigen::Vector3d d = tr.c.unitOrthogonal();  // a direction of the tag's plane of motion, tag frame
      tr.theta.resize(Fs);
      for (std::size_t f = 0; f < Fs; ++f) {
        const Eigen::Vector3d u = tr.R[f] * d;
        tr.theta[f] = std::atan2(u.dot(b2), u.dot(b1));
      }
    }
  }

  // 3. Across cameras: each axis' sense and each tag's angle offset against camera 0's first tag, then the shared
  //    alpha_f (circular mean), alpha_0 = 0.
  //    Weights: the product of the two tag poses' robust weights.
  const std::vector<double>& ref = ct[0].tags[0].theta;
  const auto pair_weights = [&](std::size_t k, std::size_t j) {
    std::vector<double> pw(Fs);
    for (std::size_t f = 0; f < Fs; ++f) pw[f] = ct[k].weight[j * Fs + f] * ct[0].weight[f];
    return pw;
  };
  for (std::size_t k = 0; k < K; ++k) {
    double best_cost = std::numeric_limits<double>::infinity();
    for (double sense : {1.0, -1.0}) {
      if (k == 0 && sense < 0.0) continue;
      double cost = 0.0;
      for (std::size_t j = 0; j < ct[k].tags.size(); ++j) {
        const std::vector<double> pw = pair_weights(k, j);
        std::vector<double> diff(Fs);
        for (std::size_t f = 0; f < Fs; ++f) diff[f] = sense * ct[k].tags[j].theta[f] - ref[f];
        const double off = CircularMean(diff, &pw);
        for (std::size_t f = 0; f < Fs; ++f) cost += pw[f] * (1.0 - std::cos(diff[f] - off));
      }
      if (cost < best_cost) {
        best_cost = cost;
        ct[k].sense = sense;
      }
    }
    if (ct[k].sense < 0.0) {  // n -> -n, b2 -> -b2 (right-handed), so theta -> -theta
      ct[k].G.col(1) *= -1.0;
      ct[k].G.col(2) *= -1.0;
      for (TagTrack& tr : ct[k].tags)
        for (double& th : tr.theta) th = -th;
    }
    for (std::size_t j = 0; j < ct[k].tags.size(); ++j) {
      const std::vector<double> pw = pair_weights(k, j);
      std::vector<double> diff(Fs);
      for (std::size_t f = 0; f < Fs; ++f) diff[f] = ct[k].tags[j].theta[f] - ref[f];
      ct[k].tags[j].offset = CircularMean(diff, &pw);
    }
  }
  Eigen::VectorXd alpha(F);
  {
    std::vector<double> samples, weights;
    for (std::size_t f = 0; f < Fs; ++f) {
      samples.clear();
      weights.clear();
      for (const auto& c : ct)
        for (std::size_t j = 0; j < c.tags.size(); ++j) {
          samples.push_back(c.tags[j].theta[f] - c.tags[j].offset);
          weights.push_back(c.weight[j * Fs + f]);
        }
      alpha[static_cast<Eigen::Index>(f)] = CircularMean(samples, &weights);
    }
    const double a0 = alpha[0];
    for (Eigen::Index f = 0; f < F; ++f) alpha[f] = Wrap(alpha[f] - a0);
    for (auto& c : ct)
      for (TagTrack& tr : c.tags) tr.offset += a0;
  }

  // 4. One linear least-squares fit of the tag centres' planar coordinates z = (G^T p)_xy (docs/math.md §D.3):
  //      camera 0:        R(alpha_f) s_tag + t_f = z                       (its planar frame is the rig's)
  //      camera k >= 1:   R(-phi_k) z - R(alpha_f) s_tag - t_f - q_k = 0,  R(-phi_k) = [[c, s], [-s, c]]
  //    Unknowns: t_f (f >= 1; t_0 = 0), (c_k, s_k, q_k) for k >= 1, s_tag (2) per tag. Normal equations; every
  //    row has at most 8 non-zeros.
  std::vector<Eigen::Index> cam_base(K, -1), tag_base;
  Eigen::Index nu = 2 * (F - 1);
  for (std::size_t k = 1; k < K; ++k) {
    cam_base[k] = nu;
    nu += 4;
  }
  std::vector<std::vector<Eigen::Index>> tag_index(K);
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t j = 0; j < ct[k].tags.size(); ++j) {
      tag_index[k].push_back(nu);
      nu += 2;
    }
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(nu, nu);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nu);
  std::array<std::pair<Eigen::Index, double>, 8> row;
  int nnz = 0;
  const auto add = [&](Eigen::Index i, double a) { row[static_cast<std::size_t>(nnz++)] = {i, a}; };
  const auto commit = [&](double b, double w) {
    for (int i = 0; i < nnz; ++i) {
      const auto [ii, ai] = row[static_cast<std::size_t>(i)];
      rhs[ii] += w * ai * b;
      for (int j = 0; j < nnz; ++j) N(ii, row[static_cast<std::size_t>(j)].first) += w * ai * row[static_cast<std::size_t>(j)].second;
    }
    nnz = 0;
  };
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t j = 0; j < ct[k].tags.size(); ++j)
      for (Eigen::Index f = 0; f < F; ++f) {
        const Eigen::Vector3d z = ct[k].G.transpose() * ct[k].tags[j].p[static_cast<std::size_t>(f)];
        const Eigen::Matrix2d Ra = PlanarRotation(alpha[f]);
        const Eigen::Index si = tag_index[k][j];
        const double w = ct[k].weight[j * Fs + static_cast<std::size_t>(f)];  // the robust weight of the pose
        for (int r = 0; r < 2; ++r) {
          const double sign = k == 0 ? 1.0 : -1.0;  // camera 0's rows: R s + t = z
          add(si, sign * Ra(r, 0));
          add(si + 1, sign * Ra(r, 1));
          if (f > 0) add(2 * (f - 1) + r, sign);
          if (k == 0) {
            commit(z[r], w);
          } else {
            const Eigen::Index cb = cam_base[k];
            add(cb, z[r]);                            // c
            add(cb + 1, r == 0 ? z.y() : -z.x());     // s
            add(cb + 2 + r, -1.0);                    // q
            commit(0.0, w);
          }
        }
      }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
  const Eigen::VectorXd x = ldlt.solve(rhs);
  if (ldlt.info() != Eigen::Success || !x.allFinite() || !(ldlt.rcond() > 1e-14))
    return Fail(why, "tag-pose start: the translations are not determined (rank deficient)");

  // 5. The perspective rig: R_k = G_k Rz(phi_k), p_k = G_k (R(phi_k) q_k, 0); then every point triangulated.
  PerspectivePlanarSolution out;
  out.utimes = normalised.utimes;
  out.angle = alpha;
  out.t = Eigen::Matrix2Xd::Zero(2, F);
  for (Eigen::Index f = 1; f < F; ++f) out.t.col(f) = x.segment<2>(2 * (f - 1));
  for (std::size_t k = 0; k < K; ++k) {
    double phi = 0.0;
    Eigen::Vector2d q = Eigen::Vector2d::Zero();
    if (k > 0) {
      const Eigen::Index cb = cam_base[k];
      phi = std::atan2(x[cb + 1], x[cb]);
      q = PlanarRotation(phi) * x.segment<2>(cb + 2);
    }
    const Eigen::Matrix3d R = ct[k].G * RotationAboutZ(phi);
    const Eigen::Vector3d p = ct[k].G * Eigen::Vector3d(q.x(), q.y(), 0.0);
    PerspectiveCameraSolution pc;
    pc.id = cams[k].id;
    pc.point_ids = cams[k].point_ids;
    pc.T_camera_rig.setIdentity();
    pc.T_camera_rig.topLeftCorner<3, 3>() = R;
    pc.T_camera_rig.topRightCorner<3, 1>() = p;
    // [x; 1] x (A_f s + b_f) = 0 with A_f = R Rz(alpha_f), b_f = R (t_f, 0) + p: 2 rows per frame, normal equations.
    const Eigen::Index Nk = static_cast<Eigen::Index>(cams[k].point_ids.size());
    pc.points.resize(3, Nk);
    std::vector<Eigen::Matrix3d> A(Fs);
    std::vector<Eigen::Vector3d> b(Fs);
    for (Eigen::Index f = 0; f < F; ++f) {
      A[static_cast<std::size_t>(f)] = R * RotationAboutZ(alpha[f]);
      b[static_cast<std::size_t>(f)] = R * Eigen::Vector3d(out.t(0, f), out.t(1, f), 0.0) + p;
    }
    for (Eigen::Index n = 0; n < Nk; ++n) {
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      Eigen::Vector3d y = Eigen::Vector3d::Zero();
      for (Eigen::Index f = 0; f < F; ++f) {
        const auto fs = static_cast<std::size_t>(f);
        for (int r = 0; r < 2; ++r) {
          const double u = cams[k].W(f, 2 * n + r);
          const Eigen::RowVector3d a = A[fs].row(r) - u * A[fs].row(2);
          const double rhs_r = u * b[fs].z() - b[fs][r];
          M += a.transpose() * a;
          y += a.transpose() * rhs_r;
        }
      }
      const Eigen::LDLT<Eigen::Matrix3d> pl(M);
      const Eigen::Vector3d s = pl.solve(y);
      if (pl.info() != Eigen::Success || !s.allFinite() || !(pl.rcond() > 1e-14)) {
        std::ostringstream os;
        os << "tag-pose start: camera '" << cams[k].id << "': point '" << cams[k].point_ids[static_cast<std::size_t>(n)]
           << "' cannot be triangulated";
        return Fail(why, os.str());
      }
      pc.points.col(n) = s;
    }
    out.cameras.push_back(std::move(pc));
  }
  if (!out.angle.allFinite() || !out.t.allFinite()) return Fail(why, "tag-pose start: non-finite motion");
  *start = std::move(out);
  return true;
}

}  // namespace rigrecon::planar
