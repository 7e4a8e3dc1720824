#include "planar/planar_solver_steps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Core>
#include <Eigen/LU>  // 2x2 / 4x4 inverse() only (closed form)

#include "linalg/linalg.h"

namespace rigrecon::planar {
namespace {

using Vector5d = Eigen::Matrix<double, 5, 1>;

double WrapAngle(double a) { return std::remainder(a, 2.0 * M_PI); }

const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0, -1, 1, 0).finished();

// Rank-l subspace of W (F x C) by block subspace iteration with Rayleigh-Ritz (MATH A.1 departure). On return
// U (F x l, orthonormal, Ritz vectors), sv (l Ritz values, descending), Z = W^T U (C x l, so Ah = Z^T rows).
void SubspaceIteration(const Eigen::MatrixXd& W, int l, int max_iterations, double tolerance, Eigen::MatrixXd* U,
                       Eigen::VectorXd* sv, Eigen::MatrixXd* Z, int* iterations) {
  const Eigen::Index F = W.rows(), C = W.cols();
  // Deterministic start (fixed seed): the result must not depend on the call.
  thread_local Eigen::MatrixXd omega;
  if (omega.rows() < C || omega.cols() != l) {
    std::mt19937 rng(12345);
    std::normal_distribution<double> normal;
    omega.resize(std::max<Eigen::Index>(C, 64), l);
    for (Eigen::Index j = 0; j < omega.cols(); ++j)
      for (Eigen::Index i = 0; i < omega.rows(); ++i) omega(i, j) = normal(rng);
  }
  Eigen::MatrixXd Y = W * omega.topRows(C);
  Eigen::MatrixXd Q(F, l);
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(l);
  linalg::SymmetricEigen eig;
  int it = 0;
  for (;;) {
    Q = linalg::HouseholderQ(Y);                    // F x l
    *Z = W.transpose() * Q;                         // C x l
    const Eigen::MatrixXd G = Z->transpose() * *Z;  // l x l = Q^T W W^T Q
    eig = linalg::SymmetricEig(G);
    ++it;
    Eigen::VectorXd ritz = eig.values.reverse().cwiseMax(0.0).cwiseSqrt();
    double change = 0.0;
    for (int i = 0; i < std::min(l, 5); ++i) change = std::max(change, std::abs(ritz[i] - previous[i]));
    previous = ritz;
    if ((it >= 2 && change <= tolerance * std::max(ritz[0], 1e-300)) || it >= max_iterations) break;
    Y = W * *Z;
  }
  const Eigen::MatrixXd E = eig.vectors.rowwise().reverse();
  *U = Q * E;
  *Z = *Z * E;
  *sv = previous;
  *iterations = it;
}

Matrix5d SymmetricFromVector(const Eigen::VectorXd& y) {
  Matrix5d Y;
  int c = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = i; j < 5; ++j) Y(i, j) = Y(j, i) = y[c++];
  return Y;
}

template <typename Result>
Result Failed(Result r, PlanarMotionStatus status, std::string message) {
  r.status = status;
  r.message = std::move(message);
  return r;
}

}  // namespace

NormalizedMeasurements NormalizeMeasurements(const PlanarMotionProblem& problem) {
  NormalizedMeasurements d;
  const int K = static_cast<int>(problem.cameras.size());
  const int F = static_cast<int>(problem.utimes.size());
  if (K == 0) return Failed(std::move(d), PlanarMotionStatus::kInvalidInput, "no cameras");
  d.cameras.resize(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const PlanarCameraObservations& c = problem.cameras[static_cast<std::size_t>(k)];
    const int n = static_cast<int>(c.point_ids.size());
    if (c.W.rows() != F || c.W.cols() != 2 * n) {
      std::ostringstream os;
      os << "camera '" << c.id << "': W is " << c.W.rows() << "x" << c.W.cols() << ", expected " << F << "x"
         << 2 * n << " (F frames x 2 N_k)";
      return Failed(std::move(d), PlanarMotionStatus::kInvalidInput, os.str());
    }
    if (!c.W.allFinite())
      return Failed(std::move(d), PlanarMotionStatus::kInvalidInput, "camera '" + c.id + "': non-finite pixels");
    d.cameras[static_cast<std::size_t>(k)].first_column = 2 * d.num_points;
    d.cameras[static_cast<std::size_t>(k)].num_points = n;
    d.num_points += n;
  }
  const int C = 2 * d.num_points;
  if (d.num_points < 2) {
    return Failed(std::move(d), PlanarMotionStatus::kTooFewPoints,
                  "need at least 2 points in total (A.10), got " + std::to_string(d.num_points));
  }
  if (F < 14) {
    return Failed(std::move(d), PlanarMotionStatus::kTooFewFrames,
                  "need at least 14 frames for a 1-D trigonometric null space (A.2), got " + std::to_string(F));
  }
  // Per-camera centroid (per image row), one global scale.
  d.W.resize(F, C);
  for (int k = 0; k < K; ++k) {
    PlanarCameraColumns& cw = d.cameras[static_cast<std::size_t>(k)];
    const Eigen::MatrixXd& Wk = problem.cameras[static_cast<std::size_t>(k)].W;
    for (int r = 0; r < 2; ++r) {
      double sum = 0.0;
      for (int n = 0; n < cw.num_points; ++n) sum += Wk.col(2 * n + r).sum();
      cw.centroid[r] = sum / (static_cast<double>(F) * cw.num_points);
    }
    for (int n = 0; n < cw.num_points; ++n)
      for (int r = 0; r < 2; ++r)
        d.W.col(cw.first_column + 2 * n + r) = Wk.col(2 * n + r).array() - cw.centroid[r];
  }
  const double rms_entry = std::sqrt(d.W.squaredNorm() / static_cast<double>(d.W.size()));
  if (!(rms_entry > 0.0)) return Failed(std::move(d), PlanarMotionStatus::kNoRotation, "the image points do not move");
  d.scale = 1.0 / rms_entry;
  d.W *= d.scale;
  return d;
}

Rank5Factorization FactorizeRank5(const Eigen::MatrixXd& W, const PlanarMotionOptions& options) {
  Rank5Factorization r;
  const Eigen::Index F = W.rows(), C = W.cols();
  r.Mh.resize(F, 5);
  // The rank-4 + ones form (Sec 5.1): always for two points; with kCentredSvd the ML rank-4 + constant fit of
  // the column-centred W (docs/math.md §A.1, the 'centred' variant; the perspective solver starts from both).
  const bool centred = options.factorization == PlanarFactorization::kCentredSvd && C > 4 && F > 5;
  r.two_points = (C == 4) || centred;
  if (centred) {
    const Eigen::MatrixXd Wc = W.rowwise() - W.colwise().mean();
    const linalg::Svd svd = linalg::BdcSvd(Wc, Eigen::ComputeThinU);
    r.singular_values = svd.singular_values;
    r.Mh.leftCols<4>() = svd.U.leftCols<4>();
    r.Mh.col(4).setConstant(1.0 / std::sqrt(static_cast<double>(F)));
  } else if (r.two_points) {
    // Sec 5.1: rank 4 + the ones column; Mh = orth([U_4, 1]).
    const linalg::Svd svd = linalg::JacobiSvd(W, Eigen::ComputeThinU);
    r.singular_values = svd.singular_values;
    const Eigen::MatrixXd U4 = svd.U;
    Eigen::VectorXd ones = Eigen::VectorXd::Ones(F);
    Eigen::VectorXd n1 = ones - U4 * (U4.transpose() * ones);
    const double n1_norm = n1.norm();
    if (!(n1_norm > options.rank_tolerance * std::sqrt(static_cast<double>(F)))) {
      return Failed(std::move(r), PlanarMotionStatus::kNoRotation,
                    "two-point case: the constant trajectory lies in the span of the tracks (degenerate)");
    }
    r.Mh.leftCols<4>() = U4;
    r.Mh.col(4) = n1 / n1_norm;
  } else if (options.factorization == PlanarFactorization::kFullSvd || std::min(F, C) <= 12) {
    const linalg::Svd svd = linalg::BdcSvd(W, Eigen::ComputeThinU);
    r.singular_values = svd.singular_values;
    r.Mh = svd.U.leftCols<5>();
  } else {
    const int l = static_cast<int>(std::min<Eigen::Index>({10, F, C}));
    Eigen::MatrixXd U, Z;
    SubspaceIteration(W, l, options.max_subspace_iterations, options.subspace_tolerance, &U, &r.singular_values, &Z,
                      &r.iterations);
    r.Mh = U.leftCols<5>();
  }
  r.Ah.noalias() = r.Mh.transpose() * W;
  r.residual2 = (W - r.Mh * r.Ah).squaredNorm();
  return r;
}

MotionRank JudgeMotionRank(const NormalizedMeasurements& data, const Rank5Factorization& fac,
                           const PlanarMotionOptions& options) {
  MotionRank m;
  const Eigen::MatrixXd& W = data.W;
  const Eigen::Index F = W.rows(), C = W.cols();
  const Eigen::VectorXd& sv = fac.singular_values;
  const int motion_dims = fac.two_points ? 4 : 5;  // singular values of W that carry motion
  double sigma = 0.0;
  if (options.pixel_noise_sigma > 0.0) {
    sigma = options.pixel_noise_sigma * data.scale;
  } else if (C > 5 && F > 5) {
    sigma = std::sqrt(fac.residual2 / (static_cast<double>(F - 5) * static_cast<double>(C - 5)));
  }
  m.noise_sigma = sigma;
  const double edge = sigma * (std::sqrt(static_cast<double>(F)) + std::sqrt(static_cast<double>(C)));
  const double threshold = std::max(options.min_motion_snr * edge, options.rank_tolerance * sv[0]);
  m.motion_snr = edge > 0.0 ? sv[motion_dims - 1] / edge : std::numeric_limits<double>::infinity();
  int rank = 0;
  for (int i = 0; i < motion_dims; ++i) rank += sv[i] > threshold ? 1 : 0;
  if (fac.two_points) rank += 1;
  m.rank = rank;
  if (rank >= 5) return m;
  // Pure translation: every camera's tracks are translates of one another (column-centred W^k has equal
  // columns per image row), up to the noise.
  bool any = false, translating = true;
  for (const PlanarCameraColumns& cw : data.cameras) {
    if (cw.num_points < 2) continue;
    any = true;
    double dev2 = 0.0;
    for (int r = 0; r < 2; ++r) {
      Eigen::VectorXd mean = Eigen::VectorXd::Zero(F);
      std::vector<Eigen::VectorXd> cols;
      for (int n = 0; n < cw.num_points; ++n) {
        const auto col = W.col(cw.first_column + 2 * n + r);
        cols.emplace_back(col.array() - col.mean());
        mean += cols.back();
      }
      mean /= cw.num_points;
      for (const auto& c : cols) dev2 += (c - mean).squaredNorm();
    }
    const double dev_entry = std::sqrt(dev2 / (2.0 * static_cast<double>(F) * (cw.num_points - 1)));
    if (dev_entry > 2.0 * sigma + 10.0 * options.rank_tolerance) translating = false;
  }
  std::ostringstream os;
  os << "motion rank " << rank << " < 5 at the noise level (s_5 / noise edge = " << m.motion_snr << ", noise "
     << sigma / data.scale << " px): ";
  if ((any && translating) || rank <= 2) {
    os << "the object does not rotate (pure translation / constant angle); rotation and camera heights "
          "are unobservable";
    return Failed(std::move(m), PlanarMotionStatus::kNoRotation, os.str());
  }
  if (rank == 3) {
    os << "the translation is a function of the angle (rotation about a fixed centre, or driving on a circle)";
    return Failed(std::move(m), PlanarMotionStatus::kRotationWithoutFreeTranslation, os.str());
  }
  os << "the translation stays on a straight line";
  return Failed(std::move(m), PlanarMotionStatus::kStraightLineTranslation, os.str());
}

TrigonometricTransform SolveTrigonometricTransform(const Eigen::MatrixXd& Mh, const Eigen::MatrixXd& Ah,
                                                   const PlanarMotionOptions& options) {
  TrigonometricTransform tr;
  const int F = static_cast<int>(Mh.rows());
  // F x 15 (padded with zero rows to 15 x 15 when F = 14: the null space is then exactly the 15th direction).
  Eigen::MatrixXd Tsys = Eigen::MatrixXd::Zero(std::max(F, 15), 15);
  for (int f = 0; f < F; ++f) {
    int c = 0;
    for (int i = 0; i < 5; ++i)
      for (int j = i; j < 5; ++j) Tsys(f, c++) = Mh(f, i) * Mh(f, j) * (i == j ? 1.0 : 2.0);
  }
  const linalg::Svd tsvd = linalg::JacobiSvd(Tsys, Eigen::ComputeFullV);
  const Eigen::VectorXd& ts = tsvd.singular_values;
  tr.trig_sv = {ts[12] / ts[0], ts[13] / ts[0], ts[14] / ts[0]};
  tr.trig_ratio = ts[13] > 0.0 ? ts[14] / ts[13] : 1.0;
  tr.trig_conditioning = ts[13] / ts[0];
  if (!(tr.trig_conditioning > options.rank_tolerance) || !(tr.trig_ratio <= options.max_trig_ratio)) {
    std::ostringstream os;
    os << "trigonometric system (A.2) has no 1-D null space: s15/s14 = " << tr.trig_ratio
       << ", s14/s1 = " << tr.trig_conditioning << " (too few distinct angles in the window)";
    return Failed(std::move(tr), PlanarMotionStatus::kTrigIllConditioned, os.str());
  }
  Matrix5d Y = SymmetricFromVector(tsvd.V.col(14));
  if (tr.trig_ratio > options.trig_search_ratio) {
    // Weakly determined null space (smooth motion, MATH C.1): the true Y has rank 3 (A.2 step 3), a generic
    // member of the 2-D near-null space span(v15, v14) has rank 5. Pick the member closest to rank 3.
    const Matrix5d Y15 = Y, Y14 = SymmetricFromVector(tsvd.V.col(13));
    auto rank3_defect = [&](double th) {
      const Matrix5d Yt = std::cos(th) * Y15 + std::sin(th) * Y14;
      Eigen::Matrix<double, 5, 1> ev = linalg::SymmetricEig(Yt, /*vectors=*/false).values.cwiseAbs();
      std::sort(ev.data(), ev.data() + 5);
      return (ev[0] * ev[0] + ev[1] * ev[1]) / ev.squaredNorm();
    };
    constexpr int kGrid = 90;
    int best = 0;
    double best_value = std::numeric_limits<double>::infinity();
    for (int i = 0; i < kGrid; ++i) {
      const double v = rank3_defect(M_PI * i / kGrid);
      if (v < best_value) best_value = v, best = i;
    }
    double lo = M_PI * (best - 1) / kGrid, hi = M_PI * (best + 1) / kGrid;  // golden-section refinement
    const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
    for (int it = 0; it < 40; ++it) {
      const double a = hi - gr * (hi - lo), b = lo + gr * (hi - lo);
      if (rank3_defect(a) < rank3_defect(b)) hi = b; else lo = a;
    }
    const double th = 0.5 * (lo + hi);
    Y = std::cos(th) * Y15 + std::sin(th) * Y14;
    tr.searched = true;
  }
  const Vector5d u = Mh.transpose() * Eigen::VectorXd::Ones(F);  // Mh u = 1 (Eq 9 linear part)
  const linalg::SymmetricEigen yeig = linalg::SymmetricEig(Y);
  // Pseudo-inverse on the 3 eigenvalues of largest magnitude (Y has rank 3, signature (2,1)).
  std::array<int, 5> order{0, 1, 2, 3, 4};
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::abs(yeig.values[a]) > std::abs(yeig.values[b]);
  });
  Matrix5d Yp = Matrix5d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vector5d e = yeig.vectors.col(order[static_cast<std::size_t>(i)]);
    Yp += e * e.transpose() / yeig.values[order[static_cast<std::size_t>(i)]];
  }
  const Matrix5d X = u * u.transpose() - (u.dot(Yp * u)) * Y;  // MATH A.2 step 3
  const linalg::SymmetricEigen xeig = linalg::SymmetricEig(X);
  const double l1 = xeig.values[4], l2 = xeig.values[3];
  if (!(l2 > 1e-12 * std::max(l1, 1e-300)) || !std::isfinite(l1)) {
    return Failed(std::move(tr), PlanarMotionStatus::kNumericalFailure,
                  "trigonometric step: X = q1 q1^T + q3 q3^T is not positive of rank 2");
  }
  Vector5d q1 = xeig.vectors.col(4) * std::sqrt(l1);
  Vector5d q3 = xeig.vectors.col(3) * std::sqrt(l2);
  {  // Gauge alpha_1 = 0.
    const double th = std::atan2(Mh.row(0).dot(q3), Mh.row(0).dot(q1));
    const Vector5d a = std::cos(th) * q1 + std::sin(th) * q3;
    const Vector5d b = -std::sin(th) * q1 + std::cos(th) * q3;
    q1 = a;
    q3 = b;
  }
  {  // Sense of rotation: net rotation >= 0.
    const Eigen::VectorXd c = Mh * q1, s = Mh * q3;
    double net = 0.0;
    for (int f = 0; f + 1 < F; ++f) net += WrapAngle(std::atan2(s[f + 1], c[f + 1]) - std::atan2(s[f], c[f]));
    if (net < 0.0) q3 = -q3;
  }
  const Vector5d q2 = u - q1;
  {
    Eigen::Matrix<double, 5, 3> G3;
    G3 << q1, q2, q3;
    const Matrix5d Qfull = linalg::HouseholderQ(G3, /*thin=*/false);
    tr.Q << q1, q2, q3, Qfull.col(3), Qfull.col(4);
  }
  bool invertible = false;
  tr.At = linalg::SolveFullPivLu(tr.Q, Ah, &invertible);  // 5 x C
  if (!invertible) {
    return Failed(std::move(tr), PlanarMotionStatus::kNumericalFailure, "Q_trig is singular (q1, q2, q3 dependent)");
  }
  tr.Mt = Mh * tr.Q;  // F x 5: [c, 1-c, s, m4, m5]
  return tr;
}

PlanarCameras ReconstructCamerasInPlane(const Eigen::MatrixXd& At, const std::vector<PlanarCameraColumns>& columns,
                                        const PlanarMotionProblem& problem, const PlanarMotionOptions& options) {
  PlanarCameras out;
  const int K = static_cast<int>(columns.size());
  const Eigen::Index C = At.cols();
  out.cameras.resize(static_cast<std::size_t>(K));
  // A.3 / A.4: E columns and per-camera planar rows pt_r (averaged over the camera's points).
  const double scale_a = std::sqrt(At.topRows<3>().squaredNorm() / static_cast<double>(C));
  for (int k = 0; k < K; ++k) {
    const PlanarCameraColumns& col = columns[static_cast<std::size_t>(k)];
    CameraInPlane& cw = out.cameras[static_cast<std::size_t>(k)];
    for (int r = 0; r < 2; ++r) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (int n = 0; n < col.num_points; ++n) sum += At.block<2, 1>(3, col.first_column + 2 * n + r);
      cw.Pt.col(r) = sum / col.num_points;
    }
    const Eigen::VectorXd s2 = linalg::JacobiSvd(cw.Pt).singular_values;
    cw.pt_conditioning = s2[0] > 0 ? s2[1] / s2[0] : 0.0;
    if (cw.pt_conditioning >= options.min_in_plane_conditioning && cw.pt_conditioning > 1e-12) {
      Eigen::Matrix2d Ebar = Eigen::Matrix2d::Zero();
      for (int n = 0; n < col.num_points; ++n)
        for (int r = 0; r < 2; ++r) {
          const int j = col.first_column + 2 * n + r;
          Ebar.col(r) += Eigen::Vector2d(At(0, j) - At(1, j), At(2, j));
        }
      Ebar /= col.num_points;
      cw.T = -Ebar * cw.Pt.inverse();  // Eq 18
      cw.has_T = true;
    }
  }
  std::vector<int> donors;
  for (int k = 0; k < K; ++k)
    if (out.cameras[static_cast<std::size_t>(k)].has_T) donors.push_back(k);
  if (donors.empty()) {
    return Failed(std::move(out), PlanarMotionStatus::kAllCamerasInMotionPlane,
                  "no camera has invertible planar rows Pt^k (A.5): every camera views along the motion "
                  "plane, so the in-plane geometry is unobservable");
  }
  std::sort(donors.begin(), donors.end(), [&](int a, int b) {
    const int na = columns[static_cast<std::size_t>(a)].num_points, nb = columns[static_cast<std::size_t>(b)].num_points;
    if ((na >= 2) != (nb >= 2)) return na >= 2;
    return out.cameras[static_cast<std::size_t>(a)].pt_conditioning >
           out.cameras[static_cast<std::size_t>(b)].pt_conditioning;
  });

  // A.5 per-camera planar reconstruction (Eqs 18-19, lambda solve).
  for (int k = 0; k < K; ++k) {
    const PlanarCameraColumns& col = columns[static_cast<std::size_t>(k)];
    CameraInPlane& cw = out.cameras[static_cast<std::size_t>(k)];
    const std::string& id = problem.cameras[static_cast<std::size_t>(k)].id;
    const int g = cw.Pt.col(0).norm() >= cw.Pt.col(1).norm() ? 0 : 1;
    const int h = 1 - g;
    const Eigen::Vector2d pg = cw.Pt.col(g), ph = cw.Pt.col(h);
    const double pg2 = pg.squaredNorm();
    if (!(pg2 > 0.0))
      return Failed(std::move(out), PlanarMotionStatus::kNumericalFailure, "camera '" + id + "' has no planar rows");
    const Eigen::Matrix2d Mp = (Eigen::Matrix2d() << pg[0], pg[1], pg[1], -pg[0]).finished();  // Mp^2 = |p|^2 I
    std::vector<int> candidates;
    if (cw.has_T && col.num_points >= 2) candidates.push_back(k);
    for (int d : donors)
      if (d != k) candidates.push_back(d);
    bool done = false;
    for (int d : candidates) {
      const Eigen::Matrix2d& T = out.cameras[static_cast<std::size_t>(d)].T;
      double spread = 0.0;
      Eigen::Vector2d num = Eigen::Vector2d::Zero();
      for (int n = 0; n < col.num_points; ++n) {
        const int jg = col.first_column + 2 * n + g, jh = col.first_column + 2 * n + h;
        const Eigen::Vector2d sigma = Mp * (Eigen::Vector2d(At(0, jg) - At(1, jg), At(2, jg)) + T * pg) / pg2;
        const Eigen::Vector2d rhs = Eigen::Vector2d(At(0, jh) - At(1, jh), At(2, jh)) + T * ph;
        spread += sigma.squaredNorm();
        // Sig(sigma)^T rhs, Sig(v) = [[v1, v2], [-v2, v1]].
        num += Eigen::Vector2d(sigma[0] * rhs[0] - sigma[1] * rhs[1], sigma[1] * rhs[0] + sigma[0] * rhs[1]);
      }
      if (!(spread * pg2 > 1e-16 * col.num_points * scale_a * scale_a)) continue;  // all sigma_n ~ 0
      cw.Pi_own.col(g) = pg;
      cw.Pi_own.col(h) = num / spread;
      done = true;
      break;
    }
    if (!done) {
      return Failed(std::move(out), PlanarMotionStatus::kNumericalFailure,
                    "camera '" + id +
                        "' cannot be reconstructed in the plane (its points coincide in the plane and no "
                        "other camera can lend the centroid gauge)");
    }
  }
  return out;
}

CameraRegistration RegisterCameras(const std::vector<CameraInPlane>& cams) {
  CameraRegistration out;
  const int K = static_cast<int>(cams.size());
  // Eq 20: Pt_i^T G Pt_j - nu_k N^(k)_ij = 0, unknowns (G11, G12, G22, nu_1 .. nu_K).
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(3 * K, 3 + K);
  const int ij[3][2] = {{0, 0}, {0, 1}, {1, 1}};
  for (int k = 0; k < K; ++k) {
    const CameraInPlane& cw = cams[static_cast<std::size_t>(k)];
    const Eigen::Matrix2d Ptn = cw.Pt / cw.Pt.norm();
    Eigen::Matrix2d Nk = cw.Pi_own.transpose() * cw.Pi_own;
    Nk /= Nk.norm();
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector2d a = Ptn.col(ij[e][0]), b = Ptn.col(ij[e][1]);
      R(3 * k + e, 0) = a[0] * b[0];
      R(3 * k + e, 1) = a[0] * b[1] + a[1] * b[0];
      R(3 * k + e, 2) = a[1] * b[1];
      R(3 * k + e, 3 + k) = -Nk(ij[e][0], ij[e][1]);
    }
  }
  const Eigen::VectorXd v = linalg::JacobiSvd(R, Eigen::ComputeFullV).V.col(2 + K);
  Eigen::Matrix2d G;
  G << v[0], v[1], v[1], v[2];
  if (G.trace() < 0) G = -G;
  const linalg::SymmetricEigen geig = linalg::SymmetricEig(G);
  if (!(geig.values[0] > 1e-12 * std::abs(geig.values[1]))) {
    return Failed(std::move(out), PlanarMotionStatus::kNumericalFailure,
                  "registration (A.6): G = Q22^T Q22 is not positive definite");
  }
  const Eigen::Matrix2d Q22 = geig.values.cwiseSqrt().asDiagonal() * geig.vectors.transpose();
  // Reflection of Q22 (not a gauge): keep the one for which every Pi^(k) is a proper similarity of Q22 Pt^k.
  double best = std::numeric_limits<double>::infinity();
  out.Q22 = Q22;
  for (int flip = 0; flip < 2; ++flip) {
    const Eigen::Matrix2d Qc = flip ? Eigen::Matrix2d(Eigen::Vector2d(1, -1).asDiagonal() * Q22) : Q22;
    double res = 0.0;
    for (const CameraInPlane& cw : cams) {
      const Eigen::Matrix2d B = Qc * cw.Pt, JB = kJ * B;
      Eigen::Matrix<double, 4, 2> A;
      A.col(0) = B.reshaped();
      A.col(1) = JB.reshaped();
      const Eigen::Vector4d target = cw.Pi_own.reshaped();
      const Eigen::Vector2d pq = linalg::SolveLeastSquares(A, target);
      res += (A * pq - target).squaredNorm() / std::max(target.squaredNorm(), 1e-300);
    }
    if (res < best) {
      best = res;
      out.Q22 = Qc;
    }
  }
  return out;
}

MetricUpgrade UpgradeToMetric(const CameraRegistration& registration, const std::vector<CameraInPlane>& cams,
                              const PlanarMotionOptions& options) {
  MetricUpgrade out;
  const int K = static_cast<int>(cams.size());
  out.cameras.resize(static_cast<std::size_t>(K));
  out.Q22 = registration.Q22;
  double mean_rho = 0.0;
  for (int k = 0; k < K; ++k) {
    MetricCamera& mc = out.cameras[static_cast<std::size_t>(k)];
    mc.Pi = out.Q22 * cams[static_cast<std::size_t>(k)].Pt;
    const linalg::SymmetricEigen neig = linalg::SymmetricEig(mc.Pi.transpose() * mc.Pi);
    const double lmin = std::max(neig.values[0], 0.0), lmax = neig.values[1];
    mc.rho = std::sqrt(lmax);
    mc.w = std::sqrt(std::max(lmax - lmin, 0.0)) * neig.vectors.col(0);
    mean_rho += mc.rho / K;
  }
  if (!(mean_rho > 0.0) || !std::isfinite(mean_rho))
    return Failed(std::move(out), PlanarMotionStatus::kNumericalFailure, "metric upgrade (A.7): zero camera scale");
  out.Q22 /= mean_rho;
  for (MetricCamera& mc : out.cameras) {
    mc.Pi /= mean_rho;
    mc.rho /= mean_rho;
    mc.w /= mean_rho;
    if (options.resolve_axis_sign && mc.w.dot(options.up_in_image) < 0.0) mc.w = -mc.w;
    mc.heights_observable = mc.w.norm() >= options.min_axis_visibility * mc.rho;
  }
  return out;
}

PlanarStepStatus SolveFinalLinearStep(const PlanarMotionProblem& problem, const NormalizedMeasurements& data,
                                      const TrigonometricTransform& trig, const MetricUpgrade& metric,
                                      PlanarMotionSolution* solution) {
  const Eigen::MatrixXd& At = trig.At;
  const Eigen::MatrixXd& Mt = trig.Mt;
  const int K = static_cast<int>(data.cameras.size());
  const int F = static_cast<int>(Mt.rows());
  const double scale = data.scale;
  const Eigen::Matrix2d Q22inv = metric.Q22.inverse();
  // Gauge Lambda_1 = Lambda_2 = 0 (Lambda = Q32 Q22^-1). Planar: per point,
  // [Pi^T; Pi^T J] sigma_n + [0; Pi^T J] c2 = [E1_n; E2_n], c2 = J Lambda_3.
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  Eigen::Vector2d hg = Eigen::Vector2d::Zero();
  auto point_rhs = [&](const PlanarCameraColumns& cw, int n) {
    const int j0 = cw.first_column + 2 * n, j1 = j0 + 1;
    return Eigen::Vector4d(At(0, j0) - At(1, j0), At(0, j1) - At(1, j1), At(2, j0), At(2, j1));
  };
  struct Blocks {
    Eigen::Matrix<double, 4, 2> A, B;
    Eigen::Matrix2d AtA_inv;
    Eigen::Matrix4d Mproj;  // I - A (A^T A)^-1 A^T
  };
  std::vector<Blocks> blocks(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const PlanarCameraColumns& cw = data.cameras[static_cast<std::size_t>(k)];
    const MetricCamera& mc = metric.cameras[static_cast<std::size_t>(k)];
    Blocks& bl = blocks[static_cast<std::size_t>(k)];
    bl.A.topRows<2>() = mc.Pi.transpose();
    bl.A.bottomRows<2>() = mc.Pi.transpose() * kJ;
    bl.B.setZero();
    bl.B.bottomRows<2>() = mc.Pi.transpose() * kJ;
    bl.AtA_inv = (bl.A.transpose() * bl.A).inverse();
    bl.Mproj = Eigen::Matrix4d::Identity() - bl.A * bl.AtA_inv * bl.A.transpose();
    Eigen::Vector4d rhs_sum = Eigen::Vector4d::Zero();
    for (int n = 0; n < cw.num_points; ++n) rhs_sum += point_rhs(cw, n);
    H += cw.num_points * bl.B.transpose() * bl.Mproj * bl.B;
    hg += bl.B.transpose() * bl.Mproj * rhs_sum;
  }
  const linalg::Svd hsvd = linalg::JacobiSvd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(hsvd.singular_values[1] > 1e-12 * hsvd.singular_values[0]))
    return {PlanarMotionStatus::kNumericalFailure, "final linear step (A.8) is singular"};
  const Eigen::Vector2d c2 = hsvd.V * (hsvd.singular_values.cwiseInverse().asDiagonal() * (hsvd.U.transpose() * hg));
  const Eigen::Vector2d lambda3 = -kJ * c2;

  solution->utimes = problem.utimes;
  solution->axis = Eigen::Vector3d::UnitZ();
  solution->plane_basis << 1, 0, 0, 1, 0, 0;
  solution->cameras.resize(static_cast<std::size_t>(K));
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int k = 0; k < K; ++k) {
    const PlanarCameraColumns& cw = data.cameras[static_cast<std::size_t>(k)];
    const MetricCamera& mc = metric.cameras[static_cast<std::size_t>(k)];
    const Blocks& bl = blocks[static_cast<std::size_t>(k)];
    PlanarCameraSolution& out = solution->cameras[static_cast<std::size_t>(k)];
    out.id = problem.cameras[static_cast<std::size_t>(k)].id;
    out.point_ids = problem.cameras[static_cast<std::size_t>(k)].point_ids;
    out.points.resize(3, cw.num_points);
    out.rho = mc.rho;
    out.heights_observable = mc.heights_observable;
    // Vertical part (row 2): at_2(n, r) = w_r z_n + b_r with mean_n z_n = 0.
    Eigen::Vector2d beta = Eigen::Vector2d::Zero();
    for (int n = 0; n < cw.num_points; ++n)
      beta += Eigen::Vector2d(At(1, cw.first_column + 2 * n), At(1, cw.first_column + 2 * n + 1));
    beta /= cw.num_points;
    const double w2 = mc.w.squaredNorm();
    for (int n = 0; n < cw.num_points; ++n) {
      const Eigen::Vector4d rhs = point_rhs(cw, n);
      out.points.col(n).head<2>() = bl.AtA_inv * bl.A.transpose() * (rhs - bl.B * c2);
      centroid += out.points.col(n).head<2>();
      const Eigen::Vector2d a2(At(1, cw.first_column + 2 * n), At(1, cw.first_column + 2 * n + 1));
      out.points(2, n) = mc.heights_observable ? mc.w.dot(a2 - beta) / w2 : 0.0;
    }
    out.P.block<2, 2>(0, 0) = mc.Pi.transpose();
    out.P.col(2) = mc.w;
    out.P.col(3) = beta;  // b^k (normalised units, gauge fixed below)
  }
  centroid /= data.num_points;
  // Motion (A.3): t_f = (Mt_f[4:5] - Mt_f[1:3] Q32) Q22^-1 = tau_f - s_f Lambda_3 (row vectors).
  solution->angle.resize(F);
  solution->t.resize(2, F);
  for (int f = 0; f < F; ++f) {
    solution->angle[f] = std::atan2(Mt(f, 2), Mt(f, 0));
    const Eigen::Vector2d tau = Q22inv.transpose() * Eigen::Vector2d(Mt(f, 3), Mt(f, 4));
    // Planar centroid of all points at 0: s -= V d  =>  t_f += R(alpha_f) d.
    solution->t.col(f) = tau - Mt(f, 2) * lambda3 + PlanarRotation(solution->angle[f]) * centroid;
  }
  const Eigen::Vector2d e = solution->t.col(0);
  solution->t.colwise() -= e;  // t_1 = 0  =>  b_r += pi_r . e
  for (int k = 0; k < K; ++k) {
    const PlanarCameraColumns& cw = data.cameras[static_cast<std::size_t>(k)];
    PlanarCameraSolution& out = solution->cameras[static_cast<std::size_t>(k)];
    out.points.topRows<2>().colwise() -= centroid;
    out.P.col(3) += metric.cameras[static_cast<std::size_t>(k)].Pi.transpose() * e;
    // Undo the pixel normalisation: x = x'/scale + c_k  =>  world / scale, b = b'/scale + c_k (P[:, :3] kept,
    // so rho is in pixels per world unit).
    out.points /= scale;
    out.P.col(3) = out.P.col(3) / scale + cw.centroid;
  }
  solution->t /= scale;
  return {};
}

}  // namespace rigrecon::planar
