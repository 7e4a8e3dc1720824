// Beyond the paper: bundle adjustment of a reference-plane result (Ceres) and the Sturm-Triggs projective
// factorisation baseline (docs/math.md §B.8) used for the comparisons of bench/refplane_paper.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

// Bundle adjustment, minimising the pixel reprojection error of every observation the result explains.
//  projective frame: every P_j (3x4) and homogeneous point (4) on a sphere (Ceres SphereManifold), so points on
//    the reference plane (W = 0) stay representable; the four reference points are fixed at the canonical basis
//    (the gauge and "perfect basis" assumption of the linear method) unless refine_reference_points.
//  metric frame: K_j fixed, R_j (angle-axis, from P_j) and centres C_j and points X_i (3-D) refined.
struct RefineOptions {
  int max_iterations = 100;
  double function_tolerance = 1e-12;
  bool refine_reference_points = false;  // projective: let the 4 reference points move too (full ML)
  // Projective: keep the basis, i.e. P_j = H_j [I | -Q_j] with H_j of the linear result fixed, refining only the
  // centres Q_j and the points (the model of the linear method; the reference points are reproduced exactly).
  // With a perfect basis (noise-free reference points) this is the maximum-likelihood estimate: 3m + 3n - 4
  // free parameters, expected RMS MlExpectedRmsExactBasis (refplane_scene.h). Ignored in metric mode.
  bool keep_basis = false;
  // Metric frame: points held at their value in the result, e.g. the four reference points put on a known
  // geometry (refplane_metric_frame.h SnapToReference): the maximum-likelihood estimate given that geometry, with
  // the gauge fixed by it (docs/math.md §B.14). Ignored in projective mode.
  std::vector<std::string> fixed_points;
  void Check() const;                    // throws InputError
};

struct RefineSummary {
  bool ok = false;           // the refined result replaced the linear one (outcome kConverged or kNotConverged)
  std::string message;
  RefineOutcome outcome = RefineOutcome::kNotRefinable;
  Status status_before = Status::kNumericalFailure;  // the linear status
  Status status_after = Status::kNumericalFailure;   // the result's status after the call
  // The objective's RMS: raw (distorted) pixels when a view has a lens (View::lens, docs/math.md §B.13), whose
  // observations are then fitted through the lens; otherwise the pixels of View::points.
  double rms_before_px = 0;
  double rms_after_px = 0;   // over the same observations as rms_before_px (non-reference in projective mode)
  double rms_all_px = 0;     // over all observations incl. the reference points
  int iterations = 0;
  double time_ms = 0;
};

// Updates result (points, plane_points, views' P and centres, rms_px, refined, rms_px_before_refine) in place.
// Runs whenever the linear result is finite and complete (IsRefinable), whatever its status, and re-judges the
// status afterwards (docs/math.md §B.11): the predicted error is rescaled by the refined residual when sigma was
// estimated from the residuals, so a linear result ILL_CONDITIONED only because the linear residual is inflated
// becomes OK; CRITICAL_CONFIGURATION stays (the data do not determine the scene). Sets result->linear_status,
// refine_outcome and status_change. Ceres stopping at max_iterations: refined result kept, status
// NOT_CONVERGED; a higher RMS or a Ceres failure: linear result kept, outcome kWorse / kFailed. Never throws.
RefineSummary RefineRefPlane(const std::vector<View>& views, RefPlaneResult* result, const RefineOptions& options = {});
// A linear result the refinement can start from: status OK, ILL_CONDITIONED or CRITICAL_CONFIGURATION (a full
// estimate was computed), >= 2 views, >= 1 point, every camera and point finite.
bool IsRefinable(const RefPlaneResult& result);

// Sturm-Triggs projective factorisation (B.8) for full visibility: per-view Hartley normalisation, unit
// homogeneous points, depths 1, then repeat {balance (3 sweeps rows/columns), rank-4 SVD, depth update} until
// the pixel RMS changes by less than `tolerance` (relative). Depth update lam_ij = x_ij . (P_j X_i) (unit x:
// the LS depth along the ray), or the literal (P_j X_i)_3 with update_third (which stalls, B.8).
struct SturmTriggsOptions {
  int max_iterations = 5000;
  double tolerance = 1e-12;
  bool update_third = false;
};
struct SturmTriggsResult {
  bool ok = false;
  std::string message;
  std::vector<Eigen::Matrix<double, 3, 4>> P;   // pixels <- projective frame, one per view
  std::map<std::string, Eigen::Vector4d> X;     // homogeneous points (every point seen in all views)
  double rms_px = 0;                            // all points
  int iterations = 0;
};
SturmTriggsResult SturmTriggs(const std::vector<View>& views, const SturmTriggsOptions& options = {});

// RMS (px) of homogeneous points X under cameras P (one per view) over the observations of `views` whose id is
// in X and, when `only` is non-empty, in `only`.
double ReprojectionRms(const std::vector<Eigen::Matrix<double, 3, 4>>& P, const std::map<std::string, Eigen::Vector4d>& X,
                       const std::vector<View>& views, const std::vector<std::string>& only = {});

}  // namespace rigrecon::refplane
