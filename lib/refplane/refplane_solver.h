// Reference-plane reconstruction: Rother & Carlsson, "Linear Multi View Reconstruction and Camera Recovery
// Using a Reference Plane", IJCV 49(2/3), 2002. Details the paper leaves open: docs/math.md §B.
//
// Problem. m views (images), n 3-D points; four coplanar reference points visible in every view. Per view j
// the basis homography H_j (3x3, pixels <- canonical basis, Eq 23, docs/math.md §B.1) maps the four reference image
// points to e1, e2, e3, (1,1,1). In that projective frame the reference plane is the plane at infinity, every
// camera is P_j = H_j [I | -Q_j] (Eq 14/15) and a normalised image point satisfies
//     p'_ij = H_j^-1 x_ij  ~  P_i - Q_j                                     (Eq 11, P_i, Q_j non-homogeneous)
// so  p'_ij x (P_i - Q_j) = 0  is LINEAR in all points and all centres at once (Eq 12-13). Stacking these
// for every observation gives S z = 0, z = (P_1..P_n, Q_1..Q_m) in R^{3(n+m)}, S sparse with 6 non-zeros per
// row (docs/math.md §B.2). Missing data = omitted rows.
//
// Rows kept (B.2): for a unit ray d = p'/|p'| we use the two rows [a^T; b^T] where (a, b) is an orthonormal
// basis of d^perp. Because [d]_x^T [d]_x = I - d d^T = a a^T + b b^T, this has exactly the same least-squares
// cost and normal matrix S^T S as all three rows of Eq 13, with 2/3 of the rows and no arbitrary choice of
// which cross-product row to drop (picking 2 of the 3 rows changes the cost with the orientation of d).
//
// Null space (B.3): S t = 0 for the three translations t_x, t_y, t_z for any data. The solution is the right
// singular vector of the smallest singular value of S restricted to span(t_x,t_y,t_z)^perp (an explicit
// gauge: sum of all points and centres = 0, |z| = 1). Gauge of the result: P -> mu P + t, Q -> mu Q + t.
//
// Weighting (departure from the paper, measured in bench/RESULTS.md): the unit-ray residual of an observation
// is |P - Q| sin(angle) in p'-space, which weights observations by depth and by the local scale of H_j. With
// Weighting::kReprojection we re-solve with the rows (1/y3) [1 0 -u; 0 1 -v] H_j, y = H_j (P_i - Q_j) from the
// previous iterate: their residual is exactly the pixel reprojection error when y3 equals the current
// projective depth, so the iteration minimises a sequence of linearised reprojection errors (the same idea
// as iterative linear triangulation). The first solve always uses unit rays. With a perfect basis its fixed
// point is the maximum-likelihood estimate of the method's own model P_j = H_j [I | -Q_j] (bundle adjustment
// that keeps H_j, RefineOptions::keep_basis, does not move it; expected RMS MlExpectedRmsExactBasis, refplane_scene.h).
// Sturm-Triggs and the free-camera bundle adjustment reach a lower RMS on the non-reference points only by
// letting the cameras miss the (exact) reference points; against the noise-free image points they are less
// accurate (bench/RESULTS.md, ## refplane). One re-solve reaches the fixed point at sigma <= 1 px.
//
// Points on the reference plane (Sec 3.1, B.5) have W = 0 and add null vectors; they are ranked by parallax,
// excluded and reconstructed separately (Eq 17, or triangulated with the recovered centres). Departure from
// docs/math.md §B.5 (measured, refplane_diagnostics_test): with k exactly on-plane points left in S the null space has
// dimension 3 + k, not 4 + k, because the true solution is no null vector any more (P_i - Q_j would have to be
// parallel to X_i in every view); with k = 1 the dimension is the generic 4 and the null vector is spurious, so
// zero-parallax points left in S are reported as kCriticalConfiguration by an explicit parallax test.
//
// Metric mode (Sec 3.3-3.4, B.7): with K_j and R_j (R_camera_world) known, H_j = K_j R_j is the infinite
// homography, p' = R_j^T K_j^-1 x and the same null space gives a metric reconstruction up to scale and
// translation; cameras K_j R_j [I | -C_j]. The reference points are then ordinary points (in S, but not in
// rms_px, which is over the non-reference observations in both modes). Near-plane points (low parallax w.r.t.
// the plane at infinity: far points) are excluded from S as in projective mode and triangulated as finite
// points with the recovered centres (Sec 5's separate reconstruction; at infinity only when their rays are
// exactly parallel). A view that sees only the reference keeps its place: it has 4 points and its R.
//
// Steps: Solve runs the named steps of refplane_solver_steps.h (PrepareViews, BuildProblem, Parallax, the
// near-plane exclusion and null-space estimate, MetricGaugeFrom, PredictError, JudgeStatus), each testable alone.
//
// Nothing in Solve() throws: every degenerate input is a Status. Options::Check() throws
// rigrecon::InputError for bad options (call it at the boundary).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"
#include "common/check.h"  // rigrecon::InputError (Options::Check)

namespace rigrecon::refplane {

// One image: camera id, exposure time and the image points it sees (point id -> pixel, x right, y down).
struct View {
  std::string camera;
  int64_t utime = 0;  // µs
  std::map<std::string, Eigen::Vector2d> points;
  // Metric mode only: intrinsics (3x3 upper triangular, pixels) and R_camera_world (maps world directions to
  // camera optical directions). Both required for every view when RefPlaneOptions::metric is true.
  std::optional<Eigen::Matrix3d> K;
  std::optional<Eigen::Matrix3d> R_camera_world;
  // Lens weighting (refplane_weighting.h, docs/math.md §B.13), all optional. whitening: point id -> W (2x2,
  // W Sigma W^T = sigma_0^2 I for the covariance Sigma of that point's undistorted pixel) applied to the two
  // re-weighted rows of S (Weighting::kReprojection); absent ids: I. lens: `points` are undistorted pixels
  // K_lens xy of this model, and distorted_points the raw pixels, which the refinement (RefineRefPlane) then
  // fits through the lens.
  std::map<std::string, Eigen::Matrix2d> whitening;
  std::optional<camera::CameraModel> lens;
  std::map<std::string, Eigen::Vector2d> distorted_points;
};

enum class Status {
  kOk = 0,
  kTooFewViews,              // fewer than 2 usable views
  kTooFewPoints,             // fewer than 2 usable (non-reference) points
  kMissingReference,         // a view lacks a reference point (MissingReferencePolicy::kFail)
  kDegenerateReference,      // three of the four reference image points collinear in a view
  kInsufficientVisibility,   // rank of S for generic points with this visibility < 3(n+m) - 4 (Sec 5, Eq 27)
  kCriticalConfiguration,    // data rank-deficient although visibility suffices (Thm 1, Thm 3, B.10)
  kIllConditioned,           // predicted 3-D error above Options::max_predicted_error (docs/math.md §B.11)
  kNumericalFailure,         // a factorisation or iteration failed (should not happen)
  kNotConverged,             // refinement (RefineRefPlane) ran out of iterations: result usable, not optimal
};
const char* StatusName(Status status);

enum class SolverPath { kAuto, kDense, kSparse };
const char* SolverPathName(SolverPath path);

enum class Weighting {
  kUnitRays,      // the paper: unit p' (optionally with B and s_ij)
  kReprojection,  // unit rays, then iteratively re-weighted rows whose residual is the pixel error (see above)
  // Measured alternative (bench/RESULTS.md): unit rays, then re-solves with the cross-product rows [p']_x
  // whitened by their first-order covariance [d]_x H^-1 diag(1,1,0) H^-T [d]_x^T (d = P_i - Q_j of the previous
  // iterate, isotropic pixel noise mapped through H_j^-1): the Sampson approximation of the pixel error.
  kWhitened,
};

enum class NearPlaneMode {
  kNone,        // every point in S
  kIterative,   // B.5 / Sec 4.2 step 8: exclude the k lowest-parallax points, keep the k with the smallest RMS
  kThreshold,   // exclude points with dis = par / max par below near_plane_threshold
  kFixedCount,  // exclude the near_plane_count lowest-parallax points
};

enum class OffPlaneReconstruction {
  kEq17,         // (x, y, w, 0): dominant direction of the unit rays p' (Eq 17)
  kTriangulate,  // homogeneous triangulation p' x (X - W Q_j) = 0 with the recovered centres ("tri")
};

enum class MissingReferencePolicy { kDropView, kFail };

struct RefPlaneOptions {
  // Solver path. kAuto: dense SVD when 3(n+m) <= dense_max_unknowns, else the sparse CHOLMOD path.
  SolverPath path = SolverPath::kAuto;
  int dense_max_unknowns = 450;

  // Metric mode: use View::K and View::R_camera_world instead of the reference points (B.7).
  bool metric = false;
  // Metric gauge: when the four reference points are among the points, their centroid is put at the origin and
  // their mean side length (1-2, 2-3, 3-4, 4-1) scaled to this value (world units); otherwise the centroid of
  // all points is the origin and their RMS radius 1.
  double metric_reference_side = 1.0;
  // Metric gauge from a known reference geometry (refplane_reference.h): world coordinates of the four reference
  // points; when set and the four are reconstructed, the least-squares scale and translation that put them there
  // (rotation: the R_camera_world of the views, e.g. from the same geometry). Replaces metric_reference_side.
  std::optional<std::array<Eigen::Vector3d, 4>> reference_world;

  Weighting weighting = Weighting::kReprojection;
  int reweight_max_iterations = 10;      // re-solves after the first (kReprojection)
  double reweight_tolerance = 1e-9;      // stop when the relative change of the pixel RMS is below this
  // Re-weighted solves fix the scale by the depth constraint sum w_ij y3_ij = #obs (a linear LS) instead of
  // |z| = 1 (an eigenvector); see refplane_solver.cc and bench/RESULTS.md.
  bool reweight_depth_constraint = true;

  // Normalisation of the first (unit-ray) solve, B.6: B of Eq 26 and the scales s_ij = dis(P_i) (Eq 24).
  // Off by default: docs/math.md §C.3 measured both as harmful or fragile (bench/RESULTS.md repeats that).
  bool use_basis_normalization = false;
  bool use_parallax_scales = false;

  NearPlaneMode near_plane = NearPlaneMode::kIterative;
  double near_plane_threshold = 0.05;    // kThreshold: dis below this is excluded (dis in [0, 1])
  int near_plane_count = 0;              // kFixedCount
  // kIterative: only points with dis below this are candidates, at most near_plane_max_excluded of them
  // (the paper tries up to n/2, which costs n/2 solves); every k up to that bound is solved.
  double near_plane_candidate_dis = 0.25;
  int near_plane_max_excluded = 10;
  // kIterative: excluding one more point must lower the RMS by this fraction (and by 1e-9 px): ties, e.g.
  // noise-free data or triangulated points, keep the smaller exclusion.
  double near_plane_min_improvement = 0.01;
  OffPlaneReconstruction off_plane = OffPlaneReconstruction::kEq17;
  // Parallax of a point = mean over ordered view pairs (B.5); at most this many views per point are used.
  int parallax_max_views = 30;

  MissingReferencePolicy missing_reference = MissingReferencePolicy::kDropView;
  // Drop points seen in < 2 views and views seeing < 2 points (repeatedly) instead of failing: a point seen
  // once adds 3 unknowns and 2 equations, a view with 1 point leaves its centre on a line.
  bool prune_underconstrained = true;

  // Visibility sufficiency (Sec 5): rank of S for random generic points and centres with the same visibility.
  bool check_visibility = true;
  uint64_t visibility_seed = 20020101;
  // Relative singular value (sigma / sigma_max) below which a singular value counts as zero: rank decisions of
  // the generic test and the null-space dimension of the data. Roundoff gives ~1e-15; generic data >> 1e-9.
  double rank_tolerance = 1e-9;
  // Noise-aware status (docs/math.md §B.11): kIllConditioned when the predicted relative 3-D error
  //   predicted_error = sigma * sqrt(sum_{k>=5} 1/s_k^2) / |z|
  // exceeds max_predicted_error, s_k the singular values of the pixel Jacobian of the final estimate (4 exact
  // zeros: translations and scale), z the stacked points and centres (centred), sigma the pixel noise:
  // pixel_sigma when > 0, else estimated from the residual (rms * sqrt(2N / (2N - 3(n+m) + 4))). Relative to
  // the RMS spread of points and centres; first order, so it is a lower bound near a critical configuration.
  double pixel_sigma = 0;              // px per coordinate; 0: estimate from the residual
  double max_predicted_error = 0.1;
  // false: skip the Jacobian factorisation (one more null-space solve of the same pattern) and the test; for
  // measuring its cost (bench/refplane_sparse). predicted_error is then 0.
  bool predict_error = true;
  // Legacy fixed gate (before §B.11): kIllConditioned also when sigma(5th last) / sigma(4th last) of the
  // unit-ray S is below this. It grows with 1/sqrt(#observations) and not with the error (§B.11), so it is off
  // by default; 0 disables it.
  double min_singular_value_ratio = 0;
  // Reference homography: three reference points count as collinear when the normalised determinant
  // |det[p_a p_b p_c]| (Hartley-normalised unit vectors) is below this.
  double reference_collinearity_tolerance = 1e-6;

  // Sparse path (block inverse iteration on S^T S + shift I with CHOLMOD; see refplane_null_space.h).
  int sparse_max_iterations = 300;
  double sparse_tolerance = 1e-14;       // relative change of the Ritz vector / values

  void Check() const;  // throws rigrecon::InputError
};

struct ViewResult {
  int input_index = -1;       // index into the views passed to Solve()
  std::string camera;
  int64_t utime = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();            // Q_j in the result frame
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();  // pixels <- homogeneous result frame
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();            // basis homography H_j (K R in metric mode)
  int num_points = 0;         // observations of this view used (reference points excluded in projective mode)
  double rms_px = 0;
};

enum class FrameKind { kProjective, kMetric };
const char* FrameKindName(FrameKind kind);

struct RefPlaneTimings {
  double total_ms = 0;
  double homographies_ms = 0;
  double visibility_check_ms = 0;
  double near_plane_ms = 0;     // parallax ranking and the exclusion search (includes its solves)
  double null_space_ms = 0;     // assembling S and the null-space solves of the final estimate
  double conditioning_ms = 0;   // the pixel Jacobian's singular values (§B.11)
};

// What the refinement (RefineRefPlane, refplane_refinement.h) did to a result.
enum class RefineOutcome {
  kNotRequested,  // linear result only
  kNotRefinable,  // the linear result is not finite and complete (no estimate to start from)
  kConverged,     // refined; Ceres converged and the RMS did not grow
  kNotConverged,  // refined result kept, but Ceres stopped at its iteration limit (status kNotConverged)
  kWorse,         // the refined RMS was higher: linear result kept
  kFailed,        // Ceres failed: linear result kept
};
const char* RefineOutcomeName(RefineOutcome outcome);

struct RefPlaneResult {
  Status status = Status::kNumericalFailure;
  std::string message;
  const char* status_name() const { return StatusName(status); }
  bool ok() const { return status == Status::kOk; }
  // One line: status, inputs used / given, RMS, predicted error, refinement, time (Ceres' BriefReport manner).
  std::string BriefReport() const;

  // Before refinement: the linear solver's own status (equal to status when not refined); the refinement's
  // outcome and why the status changed (empty when it did not).
  Status linear_status = Status::kNumericalFailure;
  std::string linear_message;
  RefineOutcome refine_outcome = RefineOutcome::kNotRequested;
  std::string status_change;

  FrameKind frame_kind = FrameKind::kProjective;
  // World units of a metric frame set by whoever fixed its scale (e.g. "m" from a tag size, refplane_metric_frame.h);
  // empty: arbitrary (projective frames, or a metric gauge without a known size).
  std::string units;
  std::array<std::string, 4> reference;
  // Off-plane points (W = 1 in the result frame).
  std::map<std::string, Eigen::Vector3d> points;
  // Points on the reference plane (W = 0): (x, y, w) = direction in the canonical basis. Holds the four
  // reference points (e1, e2, e3, (1,1,1)) in projective mode and the excluded near-plane points (Eq 17).
  std::map<std::string, Eigen::Vector3d> plane_points;
  std::vector<ViewResult> views;

  std::vector<std::string> excluded_points;  // near-plane points reconstructed separately (B.5)
  std::vector<std::string> dropped_points;   // not reconstructed: seen in < 2 usable views
  std::vector<int> dropped_views;            // input indices of views not used (missing reference, < 2 points)

  // Diagnostics.
  // Singular values of the unit-ray S of the final point set (a function of the data only; the re-weighted S
  // depends on the previous iterate): ratio sigma(5th last) / sigma(4th last) (B.3), the smallest ones
  // ascending with the 3 trivial zeros first (dense: 8, sparse: 6 with the trivial ones reported as 0).
  double singular_value_ratio = 0;
  double singular_value_ratio_final = 0;     // the same for the last (re-weighted) S
  std::vector<double> smallest_singular_values;
  double largest_singular_value = 0;         // sigma_max (estimate on the sparse path)
  int null_space_dimension = 0;              // # singular values <= rank_tolerance * sigma_max (4 = generic)
  int visibility_rank = -1;                  // rank of the generic S (-1: not checked)
  int visibility_dofs = 0;                   // 3(n+m) - 4
  SolverPath path_used = SolverPath::kAuto;
  int reweight_iterations = 0;
  int sparse_iterations = 0;
  // Noise-aware status (§B.11): the pixel noise it assumed, whether that was configured, the predicted relative
  // 3-D error (after refinement: rescaled by the refined residual), the singular values s_5, s_6, ... of the
  // pixel Jacobian times |z| (px per unit relative change, ascending).
  double sigma_px = 0;
  bool sigma_configured = false;
  double predicted_error = 0;
  double predicted_error_linear = 0;
  double max_predicted_error = 0;     // the limit the status was judged against (Options::max_predicted_error)
  std::vector<double> jacobian_singular_values;
  std::map<std::string, double> parallax_px; // B.5 parallax of every used point
  double rms_px = 0;                         // RMS reprojection error over non-reference observations (B.4),
                                             // both modes (metric: the reference points are in S, not in rms_px)
  double rms_px_unit_rays = 0;               // RMS of the first (unit-ray) solve
  bool refined = false;                      // bundle adjustment applied (refplane_refinement.h)
  double rms_px_before_refine = 0;           // rms_px of the linear solution

  int num_views_given = 0, num_points_given = 0;            // inputs passed to Solve() (points: distinct ids)
  int num_views_used = 0, num_points_used = 0;              // inputs the result explains
  int num_observations_used = 0;                            // non-reference observations in the result
  RefPlaneTimings timings;
};

namespace internal {
class SparseNullSpaceSolver;
}

// Holds the sparse solver's cached symbolic analysis between calls (re-used while the sparsity pattern of S is
// unchanged, e.g. successive windows with the same visibility). Not thread-safe; one per thread.
class RefPlaneSolver {
 public:
  explicit RefPlaneSolver(RefPlaneOptions options = {});
  ~RefPlaneSolver();
  RefPlaneSolver(RefPlaneSolver&&) noexcept;
  RefPlaneSolver& operator=(RefPlaneSolver&&) noexcept;

  const RefPlaneOptions& options() const { return options_; }

  // reference: the four reference point ids, in the order that defines the canonical basis (e1, e2, e3,
  // (1,1,1)); ignored in metric mode except for the gauge. Never throws (options are checked in the constructor).
  RefPlaneResult Solve(const std::vector<View>& views, const std::array<std::string, 4>& reference);

 private:
  RefPlaneOptions options_;
  std::unique_ptr<internal::SparseNullSpaceSolver> sparse_;
};

// Convenience: one-shot solve (options.Check() throws InputError for bad options).
RefPlaneResult SolveRefPlane(const std::vector<View>& views, const std::array<std::string, 4>& reference,
                             const RefPlaneOptions& options = {});

// RMS reprojection error (px) of `result` against the non-reference observations of `views` (B.4), both modes.
double ReprojectionRms(const RefPlaneResult& result, const std::vector<View>& views);
// The same over every observation the result explains when include_reference (the reference points too).
double ReprojectionRms(const RefPlaneResult& result, const std::vector<View>& views, bool include_reference);

}  // namespace rigrecon::refplane
