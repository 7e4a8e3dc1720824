#include "refplane/refplane_alignment.h"

#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace rigrecon::refplane {

namespace {

// Similarity normalisation of 3-D points: centroid 0, RMS distance sqrt(3).
Eigen::Matrix4d Normalizer3d(const std::vector<Eigen::Vector3d>& x) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : x) c += p;
  c /= std::max<size_t>(1, x.size());
  double r2 = 0;
  for (const auto& p : x) r2 += (p - c).squaredNorm();
  const double s = r2 > 0 ? std::sqrt(3.0 * x.size() / r2) : 1.0;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.topLeftCorner<3, 3>() *= s;
  t.topRightCorner<3, 1>() = -s * c;
  return t;
}

void Errors(const std::vector<Eigen::Vector3d>& ep, const std::vector<Eigen::Vector3d>& tp,
            const std::vector<Eigen::Vector3d>& ec, const std::vector<Eigen::Vector3d>& tc, AlignmentError* out) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : tp) c += p;
  c /= std::max<size_t>(1, tp.size());
  double spread = 0;
  for (const auto& p : tp) spread += (p - c).squaredNorm();
  spread = std::sqrt(spread / std::max<size_t>(1, tp.size()));
  double sp = 0, sc = 0, mx = 0;
  for (size_t i = 0; i < ep.size(); ++i) {
    const double d = (ep[i] - tp[i]).norm();
    sp += d * d;
    mx = std::max(mx, d);
  }
  for (size_t i = 0; i < ec.size(); ++i) {
    const double d = (ec[i] - tc[i]).norm();
    sc += d * d;
    mx = std::max(mx, d);
  }
  out->points_rel = ep.empty() ? 0 : std::sqrt(sp / ep.size()) / spread;
  out->centers_rel = ec.empty() ? 0 : std::sqrt(sc / ec.size()) / spread;
  out->max_rel = mx / spread;
  out->num_points = static_cast<int>(ep.size());
  out->num_centers = static_cast<int>(ec.size());
  out->ok = std::isfinite(out->points_rel) && std::isfinite(out->centers_rel);
}

}  // namespace

AlignmentError AlignProjective(const std::vector<Eigen::Vector4d>& est_points,
                               const std::vector<Eigen::Vector3d>& truth_points,
                               const std::vector<Eigen::Vector3d>& est_centers,
                               const std::vector<Eigen::Vector3d>& truth_centers) {
  AlignmentError out;
  std::vector<Eigen::Vector4d> e = est_points;
  for (const auto& c : est_centers) e.push_back(c.homogeneous());
  std::vector<Eigen::Vector3d> t = truth_points;
  t.insert(t.end(), truth_centers.begin(), truth_centers.end());
  if (e.size() != t.size() || e.size() < 5) return out;
  // Normalise: truth by a 3-D similarity; estimate by a similarity of its finite members.
  const Eigen::Matrix4d nt = Normalizer3d(t);
  std::vector<Eigen::Vector3d> finite;
  for (const auto& x : e)
    if (std::abs(x[3]) > 1e-12 * x.head<3>().norm()) finite.push_back(x.head<3>() / x[3]);
  const Eigen::Matrix4d ne = Normalizer3d(finite);
  Eigen::MatrixXd a(6 * e.size(), 16);
  a.setZero();
  for (size_t i = 0; i < e.size(); ++i) {
    const Eigen::Vector4d xe = (ne * e[i]).normalized();
    const Eigen::Vector4d xg = (nt * t[i].homogeneous()).normalized();
    int r = 0;
    for (int p = 0; p < 4; ++p) {
      for (int q = p + 1; q < 4; ++q) {
        // xg_p (H xe)_q - xg_q (H xe)_p = 0; H row-major in the 16 unknowns.
        for (int k = 0; k < 4; ++k) {
          a(6 * i + r, 4 * q + k) += xg[p] * xe[k];
          a(6 * i + r, 4 * p + k) -= xg[q] * xe[k];
        }
        ++r;
      }
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(15);
  Eigen::Matrix4d hn;
  for (int r = 0; r < 4; ++r) hn.row(r) = h.segment<4>(4 * r).transpose();
  out.T_truth_est = nt.inverse() * hn * ne;
  std::vector<Eigen::Vector3d> ep, ec;
  for (const auto& x : est_points) {
    const Eigen::Vector4d y = out.T_truth_est * x;
    ep.push_back(y.head<3>() / y[3]);
  }
  for (const auto& c : est_centers) {
    const Eigen::Vector4d y = out.T_truth_est * c.homogeneous();
    ec.push_back(y.head<3>() / y[3]);
  }
  Errors(ep, truth_points, ec, truth_centers, &out);
  return out;
}

AlignmentError AlignSimilarity(const std::vector<Eigen::Vector3d>& est_points,
                               const std::vector<Eigen::Vector3d>& truth_points,
                               const std::vector<Eigen::Vector3d>& est_centers,
                               const std::vector<Eigen::Vector3d>& truth_centers, bool allow_rotation) {
  AlignmentError out;
  std::vector<Eigen::Vector3d> e = est_points, t = truth_points;
  e.insert(e.end(), est_centers.begin(), est_centers.end());
  t.insert(t.end(), truth_centers.begin(), truth_centers.end());
  if (e.size() != t.size() || e.size() < 2) return out;
  Eigen::Vector3d ce = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < e.size(); ++i) {
    ce += e[i];
    ct += t[i];
  }
  ce /= e.size();
  ct /= t.size();
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  double s = 1;
  if (allow_rotation) {
    // Umeyama for the estimate and for its point reflection (a negative scale); the better fit wins.
    double best = std::numeric_limits<double>::infinity();
    for (const double sign : {1.0, -1.0}) {
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      double ve = 0;
      for (size_t i = 0; i < e.size(); ++i) {
        cov += (t[i] - ct) * (sign * (e[i] - ce)).transpose();
        ve += (e[i] - ce).squaredNorm();
      }
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
      const Eigen::Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
      const double sc = ve > 0 ? (svd.singularValues().asDiagonal() * d).trace() / ve : 1.0;
      double res = 0;
      for (size_t i = 0; i < e.size(); ++i) res += (sc * sign * r * (e[i] - ce) - (t[i] - ct)).squaredNorm();
      if (res < best) {
        best = res;
        rot = r;
        s = sc * sign;
      }
    }
  } else {
    double num = 0, den = 0;
    for (size_t i = 0; i < e.size(); ++i) {
      num += (t[i] - ct).dot(e[i] - ce);
      den += (e[i] - ce).squaredNorm();
    }
    s = den > 0 ? num / den : 1.0;
  }
  const Eigen::Vector3d tr = ct - s * rot * ce;
  out.T_truth_est.topLeftCorner<3, 3>() = s * rot;
  out.T_truth_est.topRightCorner<3, 1>() = tr;
  std::vector<Eigen::Vector3d> ep, ec;
  for (const auto& x : est_points) ep.push_back(s * rot * x + tr);
  for (const auto& x : est_centers) ec.push_back(s * rot * x + tr);
  Errors(ep, truth_points, ec, truth_centers, &out);
  return out;
}

double CameraErrorProjective(const std::vector<Eigen::Matrix<double, 3, 4>>& est,
                             const std::vector<Eigen::Matrix<double, 3, 4>>& truth, const Eigen::Matrix4d& T_truth_est) {
  const Eigen::Matrix4d hinv = T_truth_est.inverse();
  double worst = 0;
  for (size_t j = 0; j < est.size() && j < truth.size(); ++j) {
    const Eigen::Matrix<double, 3, 4> pe = (est[j] * hinv).normalized();
    const Eigen::Matrix<double, 3, 4> pt = truth[j].normalized();
    worst = std::max(worst, std::min((pe - pt).norm(), (pe + pt).norm()));
  }
  return worst;
}

AlignmentError AlignSimilarityToScene(const Scene& scene, const RefPlaneResult& result, bool allow_rotation) {
  std::vector<Eigen::Vector3d> ep, tp, ec, tc;
  for (const auto& [id, x] : result.points) {
    ep.push_back(x);
    tp.push_back(scene.points.at(id));
  }
  for (const ViewResult& v : result.views) {
    ec.push_back(v.center);
    tc.push_back(scene.cameras[v.input_index].center_world);
  }
  return AlignSimilarity(ep, tp, ec, tc, allow_rotation);
}

}  // namespace rigrecon::refplane
