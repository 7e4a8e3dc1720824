// Closed-form planar-motion reconstruction from several static affine cameras without point correspondences
// between cameras: M. Angst and M. Pollefeys, "5D Motion Subspaces for Planar Motions", ECCV 2010 (§5), with
// the steps the paper leaves to its supplement as derived in docs/math.md §A (A.0-A.8).
//
// Model (MATH A.0, paper Eq 1-3). Object point s (object frame), frame f: world point
//   X_f = R(a, alpha_f) s + V t_f,
// camera k (2x4 affine, pixels <- world): x = P^k[:, :3] X + P^k[:, 3]. All image trajectories of all cameras
// lie in the column space of M (F x 5), row f = (cos alpha_f, 1 - cos alpha_f, sin alpha_f, t_f1, t_f2).
// Output frame: axis a = e3, plane basis V = [e1 e2] (right-handed), so T_world_object(f) =
// [R(e3, alpha_f), (t_f, 0); 0 1]. Object frame = world frame at the gauge below.
//
// Pipeline (each step is a function of planar_solver_steps.h, cites docs/math.md and the paper):
//   A.1  W = [W^1 .. W^K] (F x 2 sum N_k, column 2n+r of W^k = image row r of point n), pixels normalised per
//        camera (centroid) with one global scale (so pixel noise stays equally weighted); rank-5 subspace by
//        subspace iteration (or a full SVD, option); with 4 columns the rank-4 + ones variant (§5.1).
//   A.2  trigonometric corrective transform Q_trig (Eqs 9-12, closed-form pick of the family member).
//   A.4-A.5  projection onto the plane (Eqs 15-17), per-camera planar reconstruction with the centroid gauge
//        (Eq 18), orientation gauge (Eq 19) and the lambda solve; one-point / in-plane cameras borrow T.
//   A.6  registration in one similarity frame (Eq 20); reflection of Q22 chosen by the J structure.
//   A.7  metric upgrade w^k, rho_k in closed form; per-camera sign by "the axis points up in the image".
//   A.8  final linear step (first three rows of Eq 14), solved block-wise (see departures) with the gauges
//        fixed explicitly: every camera's point centroid at height 0, planar centroid of all points at 0,
//        t_1 = 0, alpha_1 = 0, mean_k rho_k = 1 (pixels per world unit), net rotation >= 0.
//
// Departures from docs/math.md / the paper (noise-free results are identical):
//   * A.1: the rank-5 subspace comes from a block subspace iteration (Rayleigh-Ritz, block 10) instead of a full
//     SVD (Options::factorization); 4-column case: Mh = orth([U_4, 1]) (orthonormal, so u = Mh^T 1).
//   * A.8: rows 4-5 of At are averaged over the points of each camera (the model says they are equal), which
//     makes the 4+K-dimensional null space exact also with noise; then the system separates exactly into a
//     planar part (rows 1-2 and 3: the points' sigma_n and two 2-vectors of Q32, 2x2 Schur complement) and a
//     vertical part (row 2: per camera, heights and b^k in closed form). O(sum N_k) instead of a dense LS with
//     6N rows; the equations are those of A.8, only row 1 enters as row1 - row2.
//   * Degeneracy is judged against the noise level (MATH C.5): see PlanarMotionStatus.
//
// One window end to end (closed form -> refinement -> acceptance, observations -> problem): planar_pipeline.h.
// Real-time use: SolvePlanarMotion never throws for any data (only Options::Check() throws, for bad options);
// it allocates its working matrices per call (a few dozen, sized by the problem).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace rigrecon::planar {

// Image tracks of one camera over the F frames of a window.
struct PlanarCameraObservations {
  std::string id;
  std::vector<std::string> point_ids;  // N_k ids; column 2n + r of W belongs to point_ids[n], image row r
  Eigen::MatrixXd W;                   // F x 2 N_k, pixels (u = row 0, v = row 1); no missing entries
};

struct PlanarMotionProblem {
  std::vector<int64_t> utimes;                    // F frame times (µs), shared by all cameras
  std::vector<PlanarCameraObservations> cameras;  // K >= 1
};

enum class PlanarFactorization {
  kSubspaceIteration,  // rank-5 subspace by block subspace iteration (default; ~10x cheaper than a full SVD)
  kFullSvd,            // one thin BDCSVD of W (the baseline; all singular values reported)
  kCentredSvd,         // rank 4 of the column-centred W plus the ones column (MATH A.1 'centered': the ML rank-4 +
                       // constant fit); a second start for the perspective solver (docs/math.md §D.1)
};

struct PlanarMotionOptions {
  PlanarFactorization factorization = PlanarFactorization::kSubspaceIteration;
  int max_subspace_iterations = 60;          // >= 1
  double subspace_tolerance = 1e-13;         // relative change of the 5 Ritz values that stops the iteration

  // Noise level of the pixel coordinates (px, 1-sigma per coordinate) used to judge degeneracy; 0 = estimate it
  // from the rank-5 residual of W (needs 2 sum N_k > 5).
  double pixel_noise_sigma = 0.0;
  // The 5th singular value of W must exceed min_motion_snr times the expected largest singular value of the
  // noise, sigma (sqrt(F) + sqrt(2 sum N_k)) (Marchenko-Pastur edge). Below it the motion does not span the 5-D
  // subspace at this noise level (MATH C.5: rank tests alone pass garbage once there is noise). >= 1.
  double min_motion_snr = 3.0;
  // Noise-free numerical rank threshold: s_i / s_1 below this counts as zero. In (0, 1).
  double rank_tolerance = 1e-9;
  // Trigonometric step (A.2): trig_ratio = s_15 / s_14 of the F x 15 system must stay below this, else its null
  // space is not 1-D (too few frames or too few distinct angles). In (0, 1].
  double max_trig_ratio = 0.95;
  // When trig_ratio exceeds this, the null vector is picked in the 2-D space of the two smallest singular vectors
  // as the member closest to rank 3 (the true Y has rank 3; departure from MATH A.2, which takes the smallest
  // singular vector: with smooth motion and noise that vector is a mixture). In (0, 1].
  double trig_search_ratio = 0.05;
  // Final check against the noise level: a closed-form reprojection RMS above max_rms_to_noise * sqrt(2) sigma
  // (sigma as above; skipped when unknown) means the trigonometric step is not determined at this noise level
  // (status kTrigIllConditioned). MATH C.5: such outputs are 20-200 px for 0.5 px noise. >= 1.
  double max_rms_to_noise = 4.0;
  // A camera's planar rows Pt^k (A.5) count as invertible when s_min / s_max >= this: about the sine of the angle
  // between its viewing direction and the motion plane. Cameras below it borrow T from another camera. In [0, 1).
  double min_in_plane_conditioning = 1e-2;
  // A camera whose |w^k| / rho_k (A.7, ~ sine of the angle between its viewing direction and the axis) is below
  // this looks along the axis: its point heights are unobservable (named, set to 0). In [0, 1).
  double min_axis_visibility = 1e-3;

  // A.7: the per-camera sign of w^k = P^k a is chosen so that w . up_in_image > 0 (the rotation axis points up in
  // the image). Default image up = (0, -1) (image y down). resolve_axis_sign = false leaves the sign as the
  // eigen-solver returns it and names the ambiguity.
  bool resolve_axis_sign = true;
  Eigen::Vector2d up_in_image = Eigen::Vector2d(0.0, -1.0);

  // Off by default (the paper's setting has no correspondences between cameras). When on, a point id seen by two
  // cameras is taken to be the same 3-D point afterwards: the per-camera shifts along the axis (the
  // equal-height gauge of A.8) are re-estimated by least squares so that such points get equal heights, within
  // every group of cameras linked by shared ids (mean shift 0 per group). When all cameras are linked, the
  // kAxisTranslationPerCamera ambiguity is no longer reported. Planar coordinates are not touched (they are
  // already in the common object frame).
  bool use_shared_point_ids = false;

  // Throws rigrecon::InputError naming the bad field.
  void Check() const;
};

enum class PlanarMotionStatus {
  kOk,
  kInvalidInput,              // shapes disagree, non-finite pixels, no cameras
  kTooFewPoints,              // sum N_k < 2 (A.10)
  kTooFewFrames,              // F < 14: the trigonometric null space cannot be 1-D (A.2, A.10)
  kNoRotation,                // rank W < 5 and every camera's tracks are translates of each other: pure translation
  kRotationWithoutFreeTranslation,  // rank W = 3 with rotation: fixed rotation centre / driving on a circle
  kStraightLineTranslation,   // rank W = 4: translation along one line (or another rank-4 coupling)
  kTrigIllConditioned,        // A.2 null space not 1-D (trig_ratio > max_trig_ratio), e.g. too few distinct angles
  kAllCamerasInMotionPlane,   // no camera with invertible Pt^k (A.5, A.10): every camera views along the plane
  kNumericalFailure,          // a step that must succeed for valid data did not (indefinite X or G, singular LS)
  // Set by the reconstruction service (planar_motion_t, docs/formats.md), not by the closed form:
  kNoObservations,            // no camera sees an object point in every frame of the window
  kNoWindow,                  // no window has been solved yet (the accumulated rig estimate is empty)
};
const char* StatusName(PlanarMotionStatus status);
std::optional<PlanarMotionStatus> StatusFromName(const std::string& name);  // inverse of StatusName

// Residual freedoms the data cannot fix, named in the result (MATH A.9).
enum class PlanarAmbiguity {
  kAxisTranslationPerCamera,  // each camera's points share an unknown shift along the axis (fixed: centroid z=0)
  kAxisSignPerCamera,         // per-camera mirror through the motion plane (only when resolve_axis_sign = false)
  kPointHeightsUnobservable,  // this camera looks along the axis: its point heights are set to 0
};
const char* AmbiguityName(PlanarAmbiguity ambiguity);  // "axis_translation_per_camera", ...

struct PlanarAmbiguityEntry {
  PlanarAmbiguity kind;
  std::string camera_id;  // empty when it concerns every camera
};

// "kind" or "kind:camera" (the JSON spelling, PlanarResult::AmbiguityStrings) -> entry; nullopt if unknown.
std::optional<PlanarAmbiguityEntry> AmbiguityFromString(const std::string& text);

// A camera of a perspective result (PlanarCameraModel::kPerspective, planar_pipeline.h; docs/math.md §D.3): its
// intrinsics exactly as given (K in rigrecon's pixel convention, lens distortion) and its pose. A pixel of object
// point s at frame f: u = K distort(X_c[0:2] / X_c[2]), X_c = T_camera_rig [R(axis, alpha_f) s + V t_f; 1].
struct PlanarPerspectiveCamera {
  camera::CameraModel intrinsics;
  Eigen::Matrix4d T_camera_rig = Eigen::Matrix4d::Identity();  // rig-frame points -> optical frame (x right,
                                                               // y down, z forward)
};

struct PlanarCameraSolution {
  std::string id;
  Eigen::Matrix<double, 2, 4> P = Eigen::Matrix<double, 2, 4>::Zero();  // px <- world; [Pi^T | w | b]
  double rho = 0.0;                        // scale of the scaled-orthographic camera: P[:, :3] P[:, :3]^T = rho^2 I
  std::vector<std::string> point_ids;      // N_k
  Eigen::Matrix3Xd points;                 // 3 x N_k, object frame
  bool heights_observable = true;          // false: camera looks along the axis (A.7)
  // Set only by the perspective model: then P and rho above are its affine approximation (planar_pipeline.h,
  // PerspectiveAffineApproximation), kept so that every consumer of the affine model keeps working.
  std::optional<PlanarPerspectiveCamera> perspective;

  // Point `id` (object frame), or nullopt (linear search: a camera tracks tens of points).
  std::optional<Eigen::Vector3d> FindPoint(const std::string& id) const;
  // Sets point `id` (appends a column when new).
  void SetPoint(const std::string& id, const Eigen::Vector3d& s);
};

// The object's motion on the plane, shared by both camera models' solutions (docs/math.md §A.0): at frame f an
// object point s is at R(e3, angle_f) s + [t_f; 0] in the axis frame (plane_basis spans the plane, axis its normal).
struct PlanarTrajectory {
  std::vector<int64_t> utimes;             // F
  Eigen::VectorXd angle;                   // F, rad about axis, angle(0) = 0
  Eigen::Matrix2Xd t;                      // 2 x F, in plane_basis, t.col(0) = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 3, 2> plane_basis = (Eigen::Matrix<double, 3, 2>() << 1, 0, 0, 1, 0, 0).finished();

  // Object point s (object frame) at frame f, in the axis frame: R(e3, angle_f) s + [t_f; 0].
  Eigen::Vector3d ObjectToAxisFrame(Eigen::Index f, const Eigen::Vector3d& s) const;
};

struct PlanarMotionSolution : PlanarTrajectory {
  std::vector<PlanarCameraSolution> cameras;  // same order as the problem

  const PlanarCameraSolution* FindCamera(const std::string& id) const;  // nullptr when absent
  int num_frames() const { return static_cast<int>(utimes.size()); }
};

struct PlanarMotionSummary {
  PlanarMotionStatus status = PlanarMotionStatus::kNumericalFailure;
  std::string message;
  std::vector<PlanarAmbiguityEntry> ambiguities;

  // Inputs used.
  int num_frames = 0;       // F
  int num_cameras = 0;      // K
  int num_points = 0;       // sum N_k
  int num_columns = 0;      // 2 sum N_k
  double normalisation_scale = 1.0;  // normalised = scale * (pixel - camera centroid)

  // Diagnostics.
  std::vector<double> singular_values;  // of W in pixels, largest first (first 10 with subspace iteration)
  double noise_sigma_px = 0.0;          // used to judge degeneracy (given or estimated from the rank-5 residual)
  double motion_snr = 0.0;              // s_5 / (sigma (sqrt(F) + sqrt(2N))) (infinite when sigma = 0)
  int motion_rank = 0;                  // rank of W at the noise level (5 = full)
  std::vector<double> trig_sv;          // A.2: 3 smallest singular values of the F x 15 system / largest
  double trig_ratio = 0.0;              // s_15 / s_14 (~0 when the null space is well defined)
  bool trig_searched = false;           // the rank-3 search of Options::trig_search_ratio was used
  double trig_conditioning = 0.0;       // s_14 / s_1 of the F x 15 system (MATH C.1: ~1e-3 smooth, ~0.3 spread)
  double rms_px = 0.0;                  // reprojection RMS (paper §6): ||W - W_model||_F / sqrt(F sum N_k)
  double rms_rank5_px = 0.0;            // same for the unconstrained rank-5 fit (a lower bound)
  int subspace_iterations = 0;

  // Timings (ms).
  double factorization_ms = 0.0;
  double trig_ms = 0.0;
  double total_ms = 0.0;

  // A complete solution was written (status OK, or kTrigIllConditioned found by the final RMS check: then the
  // solution is a poor start that a refinement may still rescue; see planar_refinement.h).
  bool has_solution = false;

  bool ok() const { return status == PlanarMotionStatus::kOk; }
  std::string BriefReport() const;  // one line: status, F/K/N, rank, trig ratio, RMS, timings
};

// Solves the problem. Returns summary->ok(). Never throws for any data; solution is valid only when OK
// (or, as a starting point only, when summary->has_solution).
// options must have passed Check().
bool SolvePlanarMotion(const PlanarMotionProblem& problem, const PlanarMotionOptions& options,
                       PlanarMotionSolution* solution, PlanarMotionSummary* summary);

// Reprojection of the solution, in the problem's layout (F x 2 N_k per camera), and its RMS (paper §6).
Eigen::MatrixXd ReprojectCamera(const PlanarMotionSolution& solution, int camera_index);
double ReprojectionRms(const PlanarMotionProblem& problem, const PlanarMotionSolution& solution);

// Sum of squared (u, v) residuals and their count, for the reprojection RMS of either camera model (paper §6).
struct PixelRms {
  double sum_squared = 0.0;
  Eigen::Index count = 0;  // (u, v) pairs
  void Add(const Eigen::MatrixXd& predicted, const Eigen::MatrixXd& observed);  // F x 2N each
  double Rms() const;                                                          // 0 when empty
};

// R(e3, angle) restricted to the plane: [[c, -s], [s, c]].
Eigen::Matrix2d PlanarRotation(double angle);
// R(e3, angle), 3 x 3 (the rotation of the object frame in the axis frame, docs/math.md §A.0).
Eigen::Matrix3d RotationAboutZ(double angle);

}  // namespace rigrecon::planar
