#include "planar/planar_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include <Eigen/Core>

#include "linalg/linalg.h"
#include "planar/planar_solver_steps.h"

#include "common/check.h"

namespace rigrecon::planar {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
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

Eigen::Matrix3d RotationAboutZ(double angle) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R.topLeftCorner<2, 2>() = PlanarRotation(angle);
  return R;
}

Eigen::Vector3d PlanarTrajectory::ObjectToAxisFrame(Eigen::Index f, const Eigen::Vector3d& s) const {
  Eigen::Vector3d X;
  X.head<2>() = PlanarRotation(angle[f]) * s.head<2>() + t.col(f);
  X[2] = s[2];
  return X;
}

void PixelRms::Add(const Eigen::MatrixXd& predicted, const Eigen::MatrixXd& observed) {
  sum_squared += (predicted - observed).squaredNorm();
  count += observed.size() / 2;
}

double PixelRms::Rms() const { return count > 0 ? std::sqrt(sum_squared / static_cast<double>(count)) : 0.0; }

Eigen::MatrixXd ReprojectCamera(const PlanarMotionSolution& solution, int camera_index) {
  const PlanarCameraSolution& cam = solution.cameras[static_cast<std::size_t>(camera_index)];
  const Eigen::Index F = solution.angle.size();
  const Eigen::Index N = cam.points.cols();
  Eigen::MatrixXd out(F, 2 * N);
  const Eigen::Matrix<double, 2, 3> C = cam.P.leftCols<3>();
  for (Eigen::Index f = 0; f < F; ++f) {
    for (Eigen::Index n = 0; n < N; ++n) {
      const Eigen::Vector2d x = C * solution.ObjectToAxisFrame(f, cam.points.col(n)) + cam.P.col(3);
      out(f, 2 * n) = x[0];
      out(f, 2 * n + 1) = x[1];
    }
  }
  return out;
}

double ReprojectionRms(const PlanarMotionProblem& problem, const PlanarMotionSolution& solution) {
  PixelRms rms;
  for (std::size_t k = 0; k < problem.cameras.size(); ++k) {
    rms.Add(ReprojectCamera(solution, static_cast<int>(k)), problem.cameras[k].W);
  }
  return rms.Rms();
}

bool SolvePlanarMotion(const PlanarMotionProblem& problem, const PlanarMotionOptions& options,
                       PlanarMotionSolution* solution, PlanarMotionSummary* summary) {
  RIGRECON_CHECK(solution != nullptr && summary != nullptr);
  const auto t_start = Clock::now();
  *summary = PlanarMotionSummary();
  summary->num_frames = static_cast<int>(problem.utimes.size());
  summary->num_cameras = static_cast<int>(problem.cameras.size());
  // Records a step's outcome; false when it failed (the status and message are the summary's).
  auto passed = [&](const PlanarStepStatus& step) {
    if (step.ok()) return true;
    summary->status = step.status;
    summary->message = step.message;
    if (summary->status == PlanarMotionStatus::kNumericalFailure && summary->trig_ratio > options.trig_search_ratio) {
      // A later step failed because the trigonometric step was not determined (MATH C.5).
      std::ostringstream os;
      os << "trigonometric step not determined at this noise level (s15/s14 = " << summary->trig_ratio
         << "), then: " << summary->message;
      summary->status = PlanarMotionStatus::kTrigIllConditioned;
      summary->message = os.str();
    }
    summary->total_ms = Ms(t_start, Clock::now());
    return false;
  };

  const auto t_fact = Clock::now();  // factorization_ms includes the normalisation (A.1)
  const NormalizedMeasurements data = NormalizeMeasurements(problem);
  summary->num_points = data.num_points;
  summary->num_columns = 2 * data.num_points;
  if (!passed(data)) return false;
  summary->normalisation_scale = data.scale;

  const Rank5Factorization fac = FactorizeRank5(data.W, options);
  summary->subspace_iterations = fac.iterations;
  if (!passed(fac)) return false;
  const double scale = data.scale;
  summary->rms_rank5_px = std::sqrt(fac.residual2 / (static_cast<double>(summary->num_frames) * data.num_points)) / scale;
  for (Eigen::Index i = 0; i < fac.singular_values.size(); ++i)
    summary->singular_values.push_back(fac.singular_values[i] / scale);
  summary->factorization_ms = Ms(t_fact, Clock::now());

  const MotionRank rank = JudgeMotionRank(data, fac, options);
  summary->noise_sigma_px = rank.noise_sigma / scale;
  summary->motion_snr = rank.motion_snr;
  summary->motion_rank = rank.rank;
  if (!passed(rank)) return false;

  const auto t_trig = Clock::now();
  const TrigonometricTransform trig = SolveTrigonometricTransform(fac.Mh, fac.Ah, options);
  summary->trig_sv = trig.trig_sv;
  summary->trig_ratio = trig.trig_ratio;
  summary->trig_conditioning = trig.trig_conditioning;
  summary->trig_searched = trig.searched;
  summary->trig_ms = Ms(t_trig, Clock::now());
  if (!passed(trig)) return false;

  const PlanarCameras in_plane = ReconstructCamerasInPlane(trig.At, data.cameras, problem, options);
  if (!passed(in_plane)) return false;
  const CameraRegistration registration = RegisterCameras(in_plane.cameras);
  if (!passed(registration)) return false;
  const MetricUpgrade metric = UpgradeToMetric(registration, in_plane.cameras, options);
  if (!passed(metric)) return false;
  if (!passed(SolveFinalLinearStep(problem, data, trig, metric, solution))) return false;

  const int K = summary->num_cameras;
  bool all_linked = false;
  if (options.use_shared_point_ids && K >= 2) all_linked = FixAxisShiftsFromSharedIds(solution);

  summary->rms_px = ReprojectionRms(problem, *solution);
  if (!std::isfinite(summary->rms_px)) return passed({PlanarMotionStatus::kNumericalFailure, "non-finite result"});
  summary->has_solution = true;
  // Judge the closed form against the noise level (MATH C.5): when the trigonometric step is not determined at
  // this noise level (too few distinct angles, or smooth motion with strong noise), the reprojection RMS is a
  // large multiple of the noise floor sqrt(2) sigma although every rank test passed.
  if (summary->noise_sigma_px > 0.0 && summary->num_columns > 5) {
    const double floor_px = std::max(std::sqrt(2.0) * summary->noise_sigma_px, 1e-6);
    if (summary->rms_px > options.max_rms_to_noise * floor_px) {
      std::ostringstream os;
      os << "closed form not determined at this noise level: reprojection RMS " << summary->rms_px << " px = "
         << summary->rms_px / floor_px << " x the noise floor " << floor_px << " px (trig s15/s14 = "
         << summary->trig_ratio << ", s14/s1 = " << summary->trig_conditioning
         << "): too few distinct angles, or too smooth a motion for this noise";
      return passed({PlanarMotionStatus::kTrigIllConditioned, os.str()});
    }
  }
  if (K >= 2 && !all_linked) summary->ambiguities.push_back({PlanarAmbiguity::kAxisTranslationPerCamera, ""});
  if (!options.resolve_axis_sign) summary->ambiguities.push_back({PlanarAmbiguity::kAxisSignPerCamera, ""});
  for (int k = 0; k < K; ++k)
    if (!metric.cameras[static_cast<std::size_t>(k)].heights_observable)
      summary->ambiguities.push_back(
          {PlanarAmbiguity::kPointHeightsUnobservable, problem.cameras[static_cast<std::size_t>(k)].id});
  summary->status = PlanarMotionStatus::kOk;
  summary->message = "";
  for (const auto& a : summary->ambiguities)
    if (a.kind == PlanarAmbiguity::kPointHeightsUnobservable)
      summary->message += "camera '" + a.camera_id + "' looks along the axis: its point heights are unobservable. ";
  summary->total_ms = Ms(t_start, Clock::now());
  return true;
}

}  // namespace rigrecon::planar
