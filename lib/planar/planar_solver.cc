#include "planar/planar_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include <Eigen/Core>
#include <Eigen/LU>  // 2x2 / 4x4 inverse() only (closed form)

#include "linalg/linalg.h"

#include "common/check.h"

namespace rigrecon::planar {
namespace {

using Clock = std::chrono::steady_clock;
using Matrix5d = Eigen::Matrix<double, 5, 5>;
using Vector5d = Eigen::Matrix<double, 5, 1>;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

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

struct CameraWork {
  int first_column = 0;  // in W
  int num_points = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // px, per image row
  Eigen::Matrix2d Pt = Eigen::Matrix2d::Zero();        // [pt_1 pt_2] (A.3)
  double pt_conditioning = 0.0;
  bool has_T = false;
  Eigen::Matrix2d T = Eigen::Matrix2d::Zero();         // A.5 step 1 (own centroid gauge)
  Eigen::Matrix2d Pi_own = Eigen::Matrix2d::Zero();    // Pi^(k) in its own planar frame (A.5)
  Eigen::Matrix2d Pi = Eigen::Matrix2d::Zero();        // common frame, Q22 Pt^k (A.6)
  Eigen::Vector2d w = Eigen::Vector2d::Zero();         // P^k a (A.7)
  double rho = 0.0;
  bool heights_observable = true;
};

Matrix5d SymmetricFromVector(const Eigen::VectorXd& y) {
  Matrix5d Y;
  int c = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = i; j < 5; ++j) Y(i, j) = Y(j, i) = y[c++];
  return Y;
}

// Option use_shared_point_ids: LS for per-camera axis shifts beta_k with z_kn + beta_k = z_k'n + beta_k' for
// every id n seen by cameras k and k' (with observable heights); min-norm (mean 0 per linked group). Applies
// s += a beta_k, b^k -= w^k beta_k (the image-preserving per-camera gauge of A.9). Returns true when all
// cameras are linked.
bool FixAxisShiftsFromSharedIds(PlanarMotionSolution* s) {
  const int K = static_cast<int>(s->cameras.size());
  std::vector<Eigen::Vector3d> rows;  // (k, k', z_k'n - z_kn) as doubles
  std::vector<int> parent(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) parent[static_cast<std::size_t>(k)] = k;
  auto find = [&](int k) {
    while (parent[static_cast<std::size_t>(k)] != k) k = parent[static_cast<std::size_t>(k)];
    return k;
  };
  for (int k = 0; k < K; ++k)
    for (int l = k + 1; l < K; ++l) {
      const auto &a = s->cameras[static_cast<std::size_t>(k)], &b = s->cameras[static_cast<std::size_t>(l)];
      if (!a.heights_observable || !b.heights_observable) continue;
      for (std::size_t n = 0; n < a.point_ids.size(); ++n)
        for (std::size_t m = 0; m < b.point_ids.size(); ++m)
          if (a.point_ids[n] == b.point_ids[m]) {
            rows.emplace_back(k, l, b.points(2, static_cast<Eigen::Index>(m)) - a.points(2, static_cast<Eigen::Index>(n)));
            parent[static_cast<std::size_t>(find(k))] = find(l);
          }
    }
  if (rows.empty()) return false;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), K);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(rows[i][0])) = 1.0;
    A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(rows[i][1])) = -1.0;
    rhs[static_cast<Eigen::Index>(i)] = rows[i][2];
  }
  const Eigen::VectorXd beta = linalg::SolveMinNorm(A, rhs);  // min-norm
  for (int k = 0; k < K; ++k) {
    auto& c = s->cameras[static_cast<std::size_t>(k)];
    c.points.row(2).array() += beta[k];
    c.P.col(3) -= c.P.col(2) * beta[k];
  }
  for (int k = 1; k < K; ++k)
    if (find(k) != find(0)) return false;
  return true;
}

bool Fail(PlanarMotionSummary* summary, PlanarMotionStatus status, const std::string& message) {
  summary->status = status;
  summary->message = message;
  return false;
}

}  // namespace

void PlanarMotionOptions::Check() const {
  auto bad = [](const std::string& what) { throw InputError("PlanarMotionOptions: " + what); };
  if (max_subspace_iterations < 1) bad("max_subspace_iterations must be >= 1");
  if (!(subspace_tolerance > 0.0 && subspace_tolerance < 1.0)) bad("subspace_tolerance must be in (0, 1)");
  if (!(pixel_noise_sigma >= 0.0) || !std::isfinite(pixel_noise_sigma)) bad("pixel_noise_sigma must be >= 0");
  if (!(min_motion_snr >= 1.0) || !std::isfinite(min_motion_snr)) bad("min_motion_snr must be >= 1");
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) bad("rank_tolerance must be in (0, 1)");
  if (!(max_trig_ratio > 0.0 && max_trig_ratio <= 1.0)) bad("max_trig_ratio must be in (0, 1]");
  if (!(max_rms_to_noise >= 1.0)) bad("max_rms_to_noise must be >= 1");
  if (!(trig_search_ratio > 0.0 && trig_search_ratio <= 1.0)) bad("trig_search_ratio must be in (0, 1]");
  if (!(min_in_plane_conditioning >= 0.0 && min_in_plane_conditioning < 1.0))
    bad("min_in_plane_conditioning must be in [0, 1)");
  if (!(min_axis_visibility >= 0.0 && min_axis_visibility < 1.0)) bad("min_axis_visibility must be in [0, 1)");
  if (!up_in_image.allFinite() || up_in_image.norm() == 0.0) bad("up_in_image must be a finite non-zero vector");
}

const char* StatusName(PlanarMotionStatus status) {
  switch (status) {
    case PlanarMotionStatus::kOk: return "OK";
    case PlanarMotionStatus::kInvalidInput: return "INVALID_INPUT";
    case PlanarMotionStatus::kTooFewPoints: return "TOO_FEW_POINTS";
    case PlanarMotionStatus::kTooFewFrames: return "TOO_FEW_FRAMES";
    case PlanarMotionStatus::kNoRotation: return "NO_ROTATION";
    case PlanarMotionStatus::kRotationWithoutFreeTranslation: return "ROTATION_WITHOUT_FREE_TRANSLATION";
    case PlanarMotionStatus::kStraightLineTranslation: return "STRAIGHT_LINE_TRANSLATION";
    case PlanarMotionStatus::kTrigIllConditioned: return "TRIG_ILL_CONDITIONED";
    case PlanarMotionStatus::kAllCamerasInMotionPlane: return "ALL_CAMERAS_IN_MOTION_PLANE";
    case PlanarMotionStatus::kNumericalFailure: return "NUMERICAL_FAILURE";
    case PlanarMotionStatus::kNoObservations: return "NO_OBSERVATIONS";
    case PlanarMotionStatus::kNoWindow: return "NO_WINDOW";
  }
  return "UNKNOWN";
}

const char* AmbiguityName(PlanarAmbiguity ambiguity) {
  switch (ambiguity) {
    case PlanarAmbiguity::kAxisTranslationPerCamera: return "axis_translation_per_camera";
    case PlanarAmbiguity::kAxisSignPerCamera: return "axis_sign_per_camera";
    case PlanarAmbiguity::kPointHeightsUnobservable: return "point_heights_unobservable";
  }
  return "unknown";
}

std::optional<PlanarMotionStatus> StatusFromName(const std::string& name) {
  for (int i = static_cast<int>(PlanarMotionStatus::kOk); i <= static_cast<int>(PlanarMotionStatus::kNoWindow); ++i)
    if (name == StatusName(static_cast<PlanarMotionStatus>(i))) return static_cast<PlanarMotionStatus>(i);
  return std::nullopt;
}

std::optional<PlanarAmbiguityEntry> AmbiguityFromString(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  for (PlanarAmbiguity a : {PlanarAmbiguity::kAxisTranslationPerCamera, PlanarAmbiguity::kAxisSignPerCamera,
                            PlanarAmbiguity::kPointHeightsUnobservable})
    if (kind == AmbiguityName(a)) return PlanarAmbiguityEntry{a, colon == std::string::npos ? "" : text.substr(colon + 1)};
  return std::nullopt;
}

std::optional<Eigen::Vector3d> PlanarCameraSolution::FindPoint(const std::string& point_id) const {
  for (std::size_t n = 0; n < point_ids.size(); ++n)
    if (point_ids[n] == point_id) return Eigen::Vector3d(points.col(static_cast<Eigen::Index>(n)));
  return std::nullopt;
}

void PlanarCameraSolution::SetPoint(const std::string& point_id, const Eigen::Vector3d& s) {
  for (std::size_t n = 0; n < point_ids.size(); ++n)
    if (point_ids[n] == point_id) {
      points.col(static_cast<Eigen::Index>(n)) = s;
      return;
    }
  point_ids.push_back(point_id);
  points.conservativeResize(3, static_cast<Eigen::Index>(point_ids.size()));
  points.col(points.cols() - 1) = s;
}

const PlanarCameraSolution* PlanarMotionSolution::FindCamera(const std::string& camera_id) const {
  for (const auto& c : cameras)
    if (c.id == camera_id) return &c;
  return nullptr;
}

std::string PlanarMotionSummary::BriefReport() const {
  std::ostringstream os;
  os << "planar closed form: " << StatusName(status) << ", F=" << num_frames << " K=" << num_cameras
     << " N=" << num_points << ", motion rank " << motion_rank << " (s5/noise edge " << motion_snr
     << "), trig s15/s14 " << trig_ratio << ", RMS " << rms_px << " px, " << total_ms << " ms (factorization "
     << factorization_ms << ", trig " << trig_ms << ")";
  if (!message.empty()) os << ": " << message;
  return os.str();
}

Eigen::Matrix2d PlanarRotation(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return (Eigen::Matrix2d() << c, -s, s, c).finished();
}

Eigen::MatrixXd ReprojectCamera(const PlanarMotionSolution& solution, int camera_index) {
  const PlanarCameraSolution& cam = solution.cameras[static_cast<std::size_t>(camera_index)];
  const Eigen::Index F = solution.angle.size();
  const Eigen::Index N = cam.points.cols();
  Eigen::MatrixXd out(F, 2 * N);
  const Eigen::Matrix<double, 2, 3> C = cam.P.leftCols<3>();
  for (Eigen::Index f = 0; f < F; ++f) {
    const Eigen::Matrix2d R = PlanarRotation(solution.angle[f]);
    for (Eigen::Index n = 0; n < N; ++n) {
      Eigen::Vector3d X;
      X.head<2>() = R * cam.points.col(n).head<2>() + solution.t.col(f);
      X[2] = cam.points(2, n);
      const Eigen::Vector2d x = C * X + cam.P.col(3);
      out(f, 2 * n) = x[0];
      out(f, 2 * n + 1) = x[1];
    }
  }
  return out;
}

double ReprojectionRms(const PlanarMotionProblem& problem, const PlanarMotionSolution& solution) {
  double sum = 0.0;
  Eigen::Index count = 0;
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    sum += (ReprojectCamera(solution, static_cast<int>(k)) - problem.cameras[k].W).squaredNorm();
    count += problem.cameras[k].W.size() / 2;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

bool SolvePlanarMotion(const PlanarMotionProblem& problem, const PlanarMotionOptions& options,
                       PlanarMotionSolution* solution, PlanarMotionSummary* summary) {
  RIGRECON_CHECK(solution != nullptr && summary != nullptr);
  const auto t_start = Clock::now();
  *summary = PlanarMotionSummary();
  const int K = static_cast<int>(problem.cameras.size());
  const int F = static_cast<int>(problem.utimes.size());
  summary->num_frames = F;
  summary->num_cameras = K;
  auto finish = [&](bool ok) {
    if (summary->status == PlanarMotionStatus::kNumericalFailure && summary->trig_ratio > options.trig_search_ratio) {
      // A later step failed because the trigonometric step was not determined (MATH C.5).
      std::ostringstream os;
      os << "trigonometric step not determined at this noise level (s15/s14 = " << summary->trig_ratio
         << "), then: " << summary->message;
      summary->status = PlanarMotionStatus::kTrigIllConditioned;
      summary->message = os.str();
    }
    summary->total_ms = Ms(t_start, Clock::now());
    return ok;
  };

  // ---- Input checks (never throw: status values).
  if (K == 0) return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "no cameras"));
  int num_points = 0;
  std::vector<CameraWork> cams(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    const PlanarCameraObservations& c = problem.cameras[static_cast<std::size_t>(k)];
    const int n = static_cast<int>(c.point_ids.size());
    if (c.W.rows() != F || c.W.cols() != 2 * n) {
      std::ostringstream os;
      os << "camera '" << c.id << "': W is " << c.W.rows() << "x" << c.W.cols() << ", expected " << F << "x"
         << 2 * n << " (F frames x 2 N_k)";
      return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, os.str()));
    }
    if (!c.W.allFinite())
      return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "camera '" + c.id + "': non-finite pixels"));
    cams[static_cast<std::size_t>(k)].first_column = 2 * num_points;
    cams[static_cast<std::size_t>(k)].num_points = n;
    num_points += n;
  }
  const int C = 2 * num_points;
  summary->num_points = num_points;
  summary->num_columns = C;
  if (num_points < 2) {
    return finish(Fail(summary, PlanarMotionStatus::kTooFewPoints,
                       "need at least 2 points in total (A.10), got " + std::to_string(num_points)));
  }
  if (F < 14) {
    return finish(Fail(summary, PlanarMotionStatus::kTooFewFrames,
                       "need at least 14 frames for a 1-D trigonometric null space (A.2), got " +
                           std::to_string(F)));
  }

  // ---- A.1 normalised W: per-camera centroid (per image row), one global scale.
  const auto t_fact = Clock::now();
  Eigen::MatrixXd W(F, C);
  for (int k = 0; k < K; ++k) {
    CameraWork& cw = cams[static_cast<std::size_t>(k)];
    const Eigen::MatrixXd& Wk = problem.cameras[static_cast<std::size_t>(k)].W;
    for (int r = 0; r < 2; ++r) {
      double sum = 0.0;
      for (int n = 0; n < cw.num_points; ++n) sum += Wk.col(2 * n + r).sum();
      cw.centroid[r] = sum / (static_cast<double>(F) * cw.num_points);
    }
    for (int n = 0; n < cw.num_points; ++n)
      for (int r = 0; r < 2; ++r)
        W.col(cw.first_column + 2 * n + r) = Wk.col(2 * n + r).array() - cw.centroid[r];
  }
  const double rms_entry = std::sqrt(W.squaredNorm() / static_cast<double>(W.size()));
  if (!(rms_entry > 0.0)) {
    return finish(Fail(summary, PlanarMotionStatus::kNoRotation, "the image points do not move"));
  }
  const double scale = 1.0 / rms_entry;
  summary->normalisation_scale = scale;
  W *= scale;

  // Factorization W = Mh Ah (Mh F x 5 orthonormal).
  Eigen::MatrixXd Mh(F, 5), Ah(5, C);
  Eigen::VectorXd sv;
  // The rank-4 + ones form (Sec 5.1): always for two points; with kCentredSvd the ML rank-4 + constant fit of
  // the column-centred W (MATH A.1, option 'centered').
  const bool centred = options.factorization == PlanarFactorization::kCentredSvd && C > 4 && F > 5;
  bool two_points = (C == 4) || centred;
  if (centred) {
    const Eigen::MatrixXd Wc = W.rowwise() - W.colwise().mean();
    const linalg::Svd svd = linalg::BdcSvd(Wc, Eigen::ComputeThinU);
    sv = svd.singular_values;
    Mh.leftCols<4>() = svd.U.leftCols<4>();
    Mh.col(4).setConstant(1.0 / std::sqrt(static_cast<double>(F)));
  } else if (two_points) {
    // Sec 5.1: rank 4 + the ones column; Mh = orth([U_4, 1]).
    const linalg::Svd svd = linalg::JacobiSvd(W, Eigen::ComputeThinU);
    sv = svd.singular_values;
    const Eigen::MatrixXd U4 = svd.U;
    Eigen::VectorXd ones = Eigen::VectorXd::Ones(F);
    Eigen::VectorXd n1 = ones - U4 * (U4.transpose() * ones);
    const double n1_norm = n1.norm();
    if (!(n1_norm > options.rank_tolerance * std::sqrt(static_cast<double>(F)))) {
      return finish(Fail(summary, PlanarMotionStatus::kNoRotation,
                         "two-point case: the constant trajectory lies in the span of the tracks (degenerate)"));
    }
    Mh.leftCols<4>() = U4;
    Mh.col(4) = n1 / n1_norm;
  } else if (options.factorization == PlanarFactorization::kFullSvd || std::min(F, C) <= 12) {
    const linalg::Svd svd = linalg::BdcSvd(W, Eigen::ComputeThinU);
    sv = svd.singular_values;
    Mh = svd.U.leftCols<5>();
  } else {
    const int l = std::min({10, F, C});
    Eigen::MatrixXd U, Z;
    SubspaceIteration(W, l, options.max_subspace_iterations, options.subspace_tolerance, &U, &sv, &Z,
                      &summary->subspace_iterations);
    Mh = U.leftCols<5>();
  }
  Ah.noalias() = Mh.transpose() * W;
  const double residual2 = (W - Mh * Ah).squaredNorm();
  summary->rms_rank5_px = std::sqrt(residual2 / (static_cast<double>(F) * num_points)) / scale;
  summary->singular_values.resize(static_cast<std::size_t>(sv.size()));
  for (Eigen::Index i = 0; i < sv.size(); ++i) summary->singular_values[static_cast<std::size_t>(i)] = sv[i] / scale;
  summary->factorization_ms = Ms(t_fact, Clock::now());

  // ---- Rank of the motion at the noise level (MATH C.5, A.10).
  {
    const int motion_dims = two_points ? 4 : 5;  // singular values of W that carry motion
    double sigma = 0.0;
    if (options.pixel_noise_sigma > 0.0) {
      sigma = options.pixel_noise_sigma * scale;
    } else if (C > 5 && F > 5) {
      sigma = std::sqrt(residual2 / (static_cast<double>(F - 5) * (C - 5)));
    }
    summary->noise_sigma_px = sigma / scale;
    const double edge = sigma * (std::sqrt(static_cast<double>(F)) + std::sqrt(static_cast<double>(C)));
    const double threshold = std::max(options.min_motion_snr * edge, options.rank_tolerance * sv[0]);
    summary->motion_snr =
        edge > 0.0 ? sv[motion_dims - 1] / edge : std::numeric_limits<double>::infinity();
    int rank = 0;
    for (int i = 0; i < motion_dims; ++i) rank += sv[i] > threshold ? 1 : 0;
    if (two_points) rank += 1;
    summary->motion_rank = rank;
    if (rank < 5) {
      // Pure translation: every camera's tracks are translates of one another (column-centred W^k has equal
      // columns per image row), up to the noise.
      bool any = false, translating = true;
      for (const CameraWork& cw : cams) {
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
        const double dev_entry = std::sqrt(dev2 / (2.0 * F * (cw.num_points - 1)));
        if (dev_entry > 2.0 * sigma + 10.0 * options.rank_tolerance) translating = false;
      }
      std::ostringstream os;
      os << "motion rank " << rank << " < 5 at the noise level (s_5 / noise edge = " << summary->motion_snr
         << ", noise " << summary->noise_sigma_px << " px): ";
      if ((any && translating) || rank <= 2) {
        os << "the object does not rotate (pure translation / constant angle); rotation and camera heights "
              "are unobservable";
        return finish(Fail(summary, PlanarMotionStatus::kNoRotation, os.str()));
      }
      if (rank == 3) {
        os << "the translation is a function of the angle (rotation about a fixed centre, or driving on a "
              "circle)";
        return finish(Fail(summary, PlanarMotionStatus::kRotationWithoutFreeTranslation, os.str()));
      }
      os << "the translation stays on a straight line";
      return finish(Fail(summary, PlanarMotionStatus::kStraightLineTranslation, os.str()));
    }
  }

  // ---- A.2 trigonometric corrective transform.
  const auto t_trig = Clock::now();
  // F x 15 (padded with zero rows to 15 x 15 when F = 14: the null space is then exactly the 15th direction).
  Eigen::MatrixXd Tsys = Eigen::MatrixXd::Zero(std::max(F, 15), 15);
  for (int f = 0; f < F; ++f) {
    int c = 0;
    for (int i = 0; i < 5; ++i)
      for (int j = i; j < 5; ++j) Tsys(f, c++) = Mh(f, i) * Mh(f, j) * (i == j ? 1.0 : 2.0);
  }
  const linalg::Svd tsvd = linalg::JacobiSvd(Tsys, Eigen::ComputeFullV);
  const Eigen::VectorXd& ts = tsvd.singular_values;
  summary->trig_sv = {ts[12] / ts[0], ts[13] / ts[0], ts[14] / ts[0]};
  summary->trig_ratio = ts[13] > 0.0 ? ts[14] / ts[13] : 1.0;
  summary->trig_conditioning = ts[13] / ts[0];
  if (!(summary->trig_conditioning > options.rank_tolerance) || !(summary->trig_ratio <= options.max_trig_ratio)) {
    summary->trig_ms = Ms(t_trig, Clock::now());
    std::ostringstream os;
    os << "trigonometric system (A.2) has no 1-D null space: s15/s14 = " << summary->trig_ratio
       << ", s14/s1 = " << summary->trig_conditioning << " (too few distinct angles in the window)";
    return finish(Fail(summary, PlanarMotionStatus::kTrigIllConditioned, os.str()));
  }
  Matrix5d Y = SymmetricFromVector(tsvd.V.col(14));
  if (summary->trig_ratio > options.trig_search_ratio) {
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
    summary->trig_searched = true;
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
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure,
                       "trigonometric step: X = q1 q1^T + q3 q3^T is not positive of rank 2"));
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
  Matrix5d Qtrig;
  {
    Eigen::Matrix<double, 5, 3> G3;
    G3 << q1, q2, q3;
    const Matrix5d Qfull = linalg::HouseholderQ(G3, /*thin=*/false);
    Qtrig << q1, q2, q3, Qfull.col(3), Qfull.col(4);
  }
  bool qtrig_invertible = false;
  const Eigen::MatrixXd At = linalg::SolveFullPivLu(Qtrig, Ah, &qtrig_invertible);  // 5 x C
  if (!qtrig_invertible) {
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "Q_trig is singular (q1, q2, q3 dependent)"));
  }
  const Eigen::MatrixXd Mt = Mh * Qtrig;     // F x 5: [c, 1-c, s, m4, m5]
  summary->trig_ms = Ms(t_trig, Clock::now());

  // ---- A.3 / A.4: E columns and per-camera planar rows pt_r (averaged over the camera's points).
  const double scale_a = std::sqrt(At.topRows<3>().squaredNorm() / C);
  for (CameraWork& cw : cams) {
    for (int r = 0; r < 2; ++r) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (int n = 0; n < cw.num_points; ++n) sum += At.block<2, 1>(3, cw.first_column + 2 * n + r);
      cw.Pt.col(r) = sum / cw.num_points;
    }
    const Eigen::VectorXd s2 = linalg::JacobiSvd(cw.Pt).singular_values;
    cw.pt_conditioning = s2[0] > 0 ? s2[1] / s2[0] : 0.0;
    if (cw.pt_conditioning >= options.min_in_plane_conditioning && cw.pt_conditioning > 1e-12) {
      Eigen::Matrix2d Ebar = Eigen::Matrix2d::Zero();
      for (int n = 0; n < cw.num_points; ++n)
        for (int r = 0; r < 2; ++r) {
          const int j = cw.first_column + 2 * n + r;
          Ebar.col(r) += Eigen::Vector2d(At(0, j) - At(1, j), At(2, j));
        }
      Ebar /= cw.num_points;
      cw.T = -Ebar * cw.Pt.inverse();  // Eq 18
      cw.has_T = true;
    }
  }
  std::vector<int> donors;
  for (int k = 0; k < K; ++k)
    if (cams[static_cast<std::size_t>(k)].has_T) donors.push_back(k);
  if (donors.empty()) {
    return finish(Fail(summary, PlanarMotionStatus::kAllCamerasInMotionPlane,
                       "no camera has invertible planar rows Pt^k (A.5): every camera views along the motion "
                       "plane, so the in-plane geometry is unobservable"));
  }
  std::sort(donors.begin(), donors.end(), [&](int a, int b) {
    const CameraWork &ca = cams[static_cast<std::size_t>(a)], &cb = cams[static_cast<std::size_t>(b)];
    if ((ca.num_points >= 2) != (cb.num_points >= 2)) return ca.num_points >= 2;
    return ca.pt_conditioning > cb.pt_conditioning;
  });

  // ---- A.5 per-camera planar reconstruction (Eqs 18-19, lambda solve).
  for (int k = 0; k < K; ++k) {
    CameraWork& cw = cams[static_cast<std::size_t>(k)];
    const int g = cw.Pt.col(0).norm() >= cw.Pt.col(1).norm() ? 0 : 1;
    const int h = 1 - g;
    const Eigen::Vector2d pg = cw.Pt.col(g), ph = cw.Pt.col(h);
    const double pg2 = pg.squaredNorm();
    if (!(pg2 > 0.0)) {
      return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure,
                         "camera '" + problem.cameras[static_cast<std::size_t>(k)].id + "' has no planar rows"));
    }
    const Eigen::Matrix2d Mp = (Eigen::Matrix2d() << pg[0], pg[1], pg[1], -pg[0]).finished();  // Mp^2 = |p|^2 I
    std::vector<int> candidates;
    if (cw.has_T && cw.num_points >= 2) candidates.push_back(k);
    for (int d : donors)
      if (d != k) candidates.push_back(d);
    bool done = false;
    for (int d : candidates) {
      const Eigen::Matrix2d& T = cams[static_cast<std::size_t>(d)].T;
      double spread = 0.0;
      Eigen::Vector2d num = Eigen::Vector2d::Zero();
      for (int n = 0; n < cw.num_points; ++n) {
        const int jg = cw.first_column + 2 * n + g, jh = cw.first_column + 2 * n + h;
        const Eigen::Vector2d sigma = Mp * (Eigen::Vector2d(At(0, jg) - At(1, jg), At(2, jg)) + T * pg) / pg2;
        const Eigen::Vector2d rhs = Eigen::Vector2d(At(0, jh) - At(1, jh), At(2, jh)) + T * ph;
        spread += sigma.squaredNorm();
        // Sig(sigma)^T rhs, Sig(v) = [[v1, v2], [-v2, v1]].
        num += Eigen::Vector2d(sigma[0] * rhs[0] - sigma[1] * rhs[1], sigma[1] * rhs[0] + sigma[0] * rhs[1]);
      }
      if (!(spread * pg2 > 1e-16 * cw.num_points * scale_a * scale_a)) continue;  // all sigma_n ~ 0
      cw.Pi_own.col(g) = pg;
      cw.Pi_own.col(h) = num / spread;
      done = true;
      break;
    }
    if (!done) {
      return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure,
                         "camera '" + problem.cameras[static_cast<std::size_t>(k)].id +
                             "' cannot be reconstructed in the plane (its points coincide in the plane and no "
                             "other camera can lend the centroid gauge)"));
    }
  }

  // ---- A.6 registration (Eq 20): Pt_i^T G Pt_j - nu_k N^(k)_ij = 0.
  Eigen::Matrix2d Q22;
  {
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(3 * K, 3 + K);
    const int ij[3][2] = {{0, 0}, {0, 1}, {1, 1}};
    for (int k = 0; k < K; ++k) {
      const CameraWork& cw = cams[static_cast<std::size_t>(k)];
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
      return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure,
                         "registration (A.6): G = Q22^T Q22 is not positive definite"));
    }
    Q22 = geig.values.cwiseSqrt().asDiagonal() * geig.vectors.transpose();
    // Reflection of Q22 (not a gauge): keep the one for which every Pi^(k) is a proper similarity of Q22 Pt^k.
    double best = std::numeric_limits<double>::infinity();
    Eigen::Matrix2d best_Q = Q22;
    for (int flip = 0; flip < 2; ++flip) {
      const Eigen::Matrix2d Qc = flip ? Eigen::Matrix2d(Eigen::Vector2d(1, -1).asDiagonal() * Q22) : Q22;
      double res = 0.0;
      for (const CameraWork& cw : cams) {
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
        best_Q = Qc;
      }
    }
    Q22 = best_Q;
  }

  // ---- A.7 metric upgrade: rho_k, w^k; global scale mean rho = 1.
  double mean_rho = 0.0;
  for (CameraWork& cw : cams) {
    cw.Pi = Q22 * cw.Pt;
    const linalg::SymmetricEigen neig = linalg::SymmetricEig(cw.Pi.transpose() * cw.Pi);
    const double lmin = std::max(neig.values[0], 0.0), lmax = neig.values[1];
    cw.rho = std::sqrt(lmax);
    cw.w = std::sqrt(std::max(lmax - lmin, 0.0)) * neig.vectors.col(0);
    mean_rho += cw.rho / K;
  }
  if (!(mean_rho > 0.0) || !std::isfinite(mean_rho)) {
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "metric upgrade (A.7): zero camera scale"));
  }
  Q22 /= mean_rho;
  for (int k = 0; k < K; ++k) {
    CameraWork& cw = cams[static_cast<std::size_t>(k)];
    cw.Pi /= mean_rho;
    cw.rho /= mean_rho;
    cw.w /= mean_rho;
    if (options.resolve_axis_sign && cw.w.dot(options.up_in_image) < 0.0) cw.w = -cw.w;
    cw.heights_observable = cw.w.norm() >= options.min_axis_visibility * cw.rho;
  }
  const Eigen::Matrix2d Q22inv = Q22.inverse();

  // ---- A.8 final linear step, block-wise (see header). Gauge Lambda_1 = Lambda_2 = 0 (Lambda = Q32 Q22^-1).
  // Planar: per point, [Pi^T; Pi^T J] sigma_n + [0; Pi^T J] c2 = [E1_n; E2_n], c2 = J Lambda_3.
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  Eigen::Vector2d hg = Eigen::Vector2d::Zero();
  auto point_rhs = [&](const CameraWork& cw, int n) {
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
    const CameraWork& cw = cams[static_cast<std::size_t>(k)];
    Blocks& bl = blocks[static_cast<std::size_t>(k)];
    bl.A.topRows<2>() = cw.Pi.transpose();
    bl.A.bottomRows<2>() = cw.Pi.transpose() * kJ;
    bl.B.setZero();
    bl.B.bottomRows<2>() = cw.Pi.transpose() * kJ;
    bl.AtA_inv = (bl.A.transpose() * bl.A).inverse();
    bl.Mproj = Eigen::Matrix4d::Identity() - bl.A * bl.AtA_inv * bl.A.transpose();
    Eigen::Vector4d rhs_sum = Eigen::Vector4d::Zero();
    for (int n = 0; n < cw.num_points; ++n) rhs_sum += point_rhs(cw, n);
    H += cw.num_points * bl.B.transpose() * bl.Mproj * bl.B;
    hg += bl.B.transpose() * bl.Mproj * rhs_sum;
  }
  const linalg::Svd hsvd = linalg::JacobiSvd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(hsvd.singular_values[1] > 1e-12 * hsvd.singular_values[0])) {
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "final linear step (A.8) is singular"));
  }
  const Eigen::Vector2d c2 = hsvd.V * (hsvd.singular_values.cwiseInverse().asDiagonal() * (hsvd.U.transpose() * hg));
  const Eigen::Vector2d lambda3 = -kJ * c2;

  solution->utimes = problem.utimes;
  solution->axis = Eigen::Vector3d::UnitZ();
  solution->plane_basis << 1, 0, 0, 1, 0, 0;
  solution->cameras.resize(static_cast<std::size_t>(K));
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int k = 0; k < K; ++k) {
    const CameraWork& cw = cams[static_cast<std::size_t>(k)];
    const Blocks& bl = blocks[static_cast<std::size_t>(k)];
    PlanarCameraSolution& out = solution->cameras[static_cast<std::size_t>(k)];
    out.id = problem.cameras[static_cast<std::size_t>(k)].id;
    out.point_ids = problem.cameras[static_cast<std::size_t>(k)].point_ids;
    out.points.resize(3, cw.num_points);
    out.rho = cw.rho;
    out.heights_observable = cw.heights_observable;
    // Vertical part (row 2): at_2(n, r) = w_r z_n + b_r with mean_n z_n = 0.
    Eigen::Vector2d beta = Eigen::Vector2d::Zero();
    for (int n = 0; n < cw.num_points; ++n)
      beta += Eigen::Vector2d(At(1, cw.first_column + 2 * n), At(1, cw.first_column + 2 * n + 1));
    beta /= cw.num_points;
    const double w2 = cw.w.squaredNorm();
    for (int n = 0; n < cw.num_points; ++n) {
      const Eigen::Vector4d rhs = point_rhs(cw, n);
      out.points.col(n).head<2>() = bl.AtA_inv * bl.A.transpose() * (rhs - bl.B * c2);
      centroid += out.points.col(n).head<2>();
      const Eigen::Vector2d a2(At(1, cw.first_column + 2 * n), At(1, cw.first_column + 2 * n + 1));
      out.points(2, n) = cw.heights_observable ? cw.w.dot(a2 - beta) / w2 : 0.0;
    }
    out.P.block<2, 2>(0, 0) = cw.Pi.transpose();
    out.P.col(2) = cw.w;
    out.P.col(3) = beta;  // b^k (normalised units, gauge fixed below)
  }
  centroid /= num_points;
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
    const CameraWork& cw = cams[static_cast<std::size_t>(k)];
    PlanarCameraSolution& out = solution->cameras[static_cast<std::size_t>(k)];
    out.points.topRows<2>().colwise() -= centroid;
    out.P.col(3) += cw.Pi.transpose() * e;
    // Undo the pixel normalisation: x = x'/scale + c_k  =>  world / scale, b = b'/scale + c_k (P[:, :3] kept,
    // so rho is in pixels per world unit).
    out.points /= scale;
    out.P.col(3) = out.P.col(3) / scale + cw.centroid;
  }
  solution->t /= scale;

  bool all_linked = false;
  if (options.use_shared_point_ids && K >= 2) all_linked = FixAxisShiftsFromSharedIds(solution);

  summary->rms_px = ReprojectionRms(problem, *solution);
  if (!std::isfinite(summary->rms_px)) {
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "non-finite result"));
  }
  summary->has_solution = true;
  // Judge the closed form against the noise level (MATH C.5): when the trigonometric step is not determined at
  // this noise level (too few distinct angles, or smooth motion with strong noise), the reprojection RMS is a
  // large multiple of the noise floor sqrt(2) sigma although every rank test passed.
  if (summary->noise_sigma_px > 0.0 && C > 5) {
    const double floor_px = std::max(std::sqrt(2.0) * summary->noise_sigma_px, 1e-6);
    if (summary->rms_px > options.max_rms_to_noise * floor_px) {
      std::ostringstream os;
      os << "closed form not determined at this noise level: reprojection RMS " << summary->rms_px << " px = "
         << summary->rms_px / floor_px << " x the noise floor " << floor_px << " px (trig s15/s14 = "
         << summary->trig_ratio << ", s14/s1 = " << summary->trig_conditioning
         << "): too few distinct angles, or too smooth a motion for this noise";
      return finish(Fail(summary, PlanarMotionStatus::kTrigIllConditioned, os.str()));
    }
  }
  if (K >= 2 && !all_linked) summary->ambiguities.push_back({PlanarAmbiguity::kAxisTranslationPerCamera, ""});
  if (!options.resolve_axis_sign) summary->ambiguities.push_back({PlanarAmbiguity::kAxisSignPerCamera, ""});
  for (int k = 0; k < K; ++k)
    if (!cams[static_cast<std::size_t>(k)].heights_observable)
      summary->ambiguities.push_back(
          {PlanarAmbiguity::kPointHeightsUnobservable, problem.cameras[static_cast<std::size_t>(k)].id});
  summary->status = PlanarMotionStatus::kOk;
  summary->message = "";
  for (const auto& a : summary->ambiguities)
    if (a.kind == PlanarAmbiguity::kPointHeightsUnobservable)
      summary->message += "camera '" + a.camera_id + "' looks along the axis: its point heights are unobservable. ";
  return finish(true);
}

}  // namespace rigrecon::planar
