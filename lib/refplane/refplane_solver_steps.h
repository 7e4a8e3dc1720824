// The steps of the reference-plane solver (refplane_solver.h), one function per section of docs/math.md §B and
// of the paper (Rother & Carlsson, IJCV 2002, Secs 3-5), each with a small typed result so that it can be tested
// alone (refplane_solver_steps_test.cc). RefPlaneSolver::Solve runs them in this order:
//
//   PrepareViews           B.1 / B.7  per view H_j (basis homography, Eq 23) or K_j R_j (metric); drops views
//   BuildProblem           B.2        pruning (points in >= 2 views, views with >= 2 points), unit rays p'
//   (visibility check)     Sec 5      generic rank of S with this visibility        } inside Solve: they share
//   Parallax               B.5        parallax of every point (px; metric: f x ray angle)   the sparse solver's
//   (near-plane exclusion) B.5        threshold / count / iterative search          } cached analysis
//   (null-space estimate)  B.3, B.6   unit-ray solve, then re-weighted re-solves    }
//   MetricGaugeFrom        B.7, B.12  scale and translation of the metric frame
//   PredictError           B.11       sigma, the pixel Jacobian's weakest directions -> predicted 3-D error
//   JudgeStatus            B.10-B.11  critical configuration, numerical failure, ill-conditioning
//
// A step that fails returns the status Solve reports. None throws.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_null_space.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

// Status of a step: kOk, or the status (and message) the solver reports.
struct RefPlaneStepStatus {
  Status status = Status::kOk;
  std::string message;
  bool ok() const { return status == Status::kOk; }
};

struct Obs {
  int point = 0;            // index into Problem::point_ids
  Eigen::Vector2d px;       // pixel
  Eigen::Vector3d ray;      // unit p' = H^-1 x (B.1); metric: the world direction R^T K^-1 x
  Eigen::Matrix2d W = Eigen::Matrix2d::Identity();  // whitening of the re-weighted rows (View::whitening, §B.13)
};

struct PreparedView {
  int input = 0;                                       // index into the views passed to Solve
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();     // pixels <- canonical basis (K R in metric mode)
  Eigen::Matrix3d Hinv = Eigen::Matrix3d::Identity();
  std::vector<Obs> obs;
  std::map<std::string, Eigen::Matrix2d> whitening;    // View::whitening of the input view
};

// The data after validation and pruning: views with their homographies and the non-reference observations
// (metric mode: the reference points are ordinary points).
struct Problem {
  std::vector<PreparedView> views;
  std::vector<std::string> point_ids;
  std::vector<std::vector<std::pair<int, int>>> point_obs;  // per point: (view index, obs index)
};

struct PreparedViews : RefPlaneStepStatus {
  std::vector<PreparedView> views;  // H, Hinv, input; obs empty
  // Per prepared view: the points that enter S (projective mode: without the reference points).
  std::vector<std::vector<std::pair<std::string, Eigen::Vector2d>>> points;
  std::vector<int> dropped_views;   // input indices: non-finite pixels, no reference (kDropView), no K or R
};
// kMissingReference (ids not distinct in projective mode; a view without the reference or without K, R when
// options.missing_reference is kFail), kDegenerateReference (three reference points collinear; singular K R),
// kTooFewViews (< 2 prepared views).
PreparedViews PrepareViews(const std::vector<View>& views, const std::array<std::string, 4>& reference,
                           const RefPlaneOptions& options);

struct BuiltProblem : RefPlaneStepStatus {
  Problem problem;
  std::vector<int> dropped_views;          // input indices of views pruned here (< 2 points left)
  std::vector<std::string> dropped_points; // seen in < 2 kept views
  int num_observations = 0;
};
// Pruning (options.prune_underconstrained) and the rays. kTooFewPoints (< 2 points), kTooFewViews (< 2 views).
BuiltProblem BuildProblem(const PreparedViews& prepared, const RefPlaneOptions& options);

// Parallax of every point (B.5): the mean over ordered pairs of views seeing it (at most max_views) of
// |x_k - dehom(H_k H_j^-1 x_j)| px; metric: f_k times the angle between the world rays, f_k = sqrt |det K_k R_k|.
std::vector<double> Parallax(const Problem& problem, int max_views, bool metric);

// One null-space estimate of the points and centres (the solver's internal iterate).
struct Estimate {
  bool ok = false;
  std::string message;
  std::vector<Eigen::Vector4d> X;   // homogeneous per point (W = 1 finite; W = 0 on the plane)
  std::vector<Eigen::Vector3d> Q;   // per view
  std::vector<bool> used;           // point was in S
  internal::NullSpaceSolution ns;       // the solve that gave X, Q
  internal::NullSpaceSolution ns_unit;  // the first (unit-ray) solve: the data-only diagnostics
  double rms = 0;
  double rms_unit_rays = 0;
  int reweights = 0;
  SolverPath path = SolverPath::kAuto;
};

// The metric frame (B.7, B.12): X_world = scale * (X - center) + origin for points and centres.
struct MetricGauge {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  enum class Kind { kReferenceWorld, kReferenceSide, kPointSpread } kind = Kind::kPointSpread;
};
// `reference_points`: the indices (into estimate.X) of the four reference points in reference order, or fewer
// when some are not reconstructed finite. options.reference_world -> least-squares scale and translation onto
// the declared points (B.12); else the reference's centroid at the origin and its mean side
// options.metric_reference_side; else (not all four) the points' centroid and RMS radius 1.
MetricGauge MetricGaugeFrom(const Estimate& estimate, const std::vector<int>& reference_points,
                            const RefPlaneOptions& options);
void ApplyMetricGauge(const MetricGauge& gauge, Estimate* estimate);

struct PredictedError {
  double sigma_px = 0;           // configured (options.pixel_sigma) or from the residual of the points in S
  bool sigma_configured = false;
  double predicted_error = 0;    // (B.11.1); 0 when !options.predict_error or sigma = 0; inf without a Jacobian
  std::vector<double> jacobian_singular_values;  // s_5, s_6, ... times |z|
};
// `relative_jacobian_sv`: the pixel Jacobian's s_5, s_6, ... times |z| of `estimate` (empty: not factorised).
PredictedError PredictError(const Problem& problem, const Estimate& estimate,
                            const std::vector<double>& relative_jacobian_sv, const RefPlaneOptions& options);

// What the status of a linear estimate depends on.
struct StatusInputs {
  const Problem* problem = nullptr;
  const std::vector<View>* views = nullptr;
  const Estimate* estimate = nullptr;
  const std::vector<double>* parallax = nullptr;
  int null_space_dimension = 4;
  double singular_value_ratio = 0;
  double rms_px = 0;
  const PredictedError* prediction = nullptr;
};
// kCriticalConfiguration (points without parallax in S; null space > 4, the recognised Thm 1/3 case named),
// kNumericalFailure (non-finite RMS), kIllConditioned (predicted error > options.max_predicted_error, or the
// legacy ratio gate), else kOk; the message carries the null-space solvers' notes.
RefPlaneStepStatus JudgeStatus(const StatusInputs& inputs, const RefPlaneOptions& options);

}  // namespace rigrecon::refplane
