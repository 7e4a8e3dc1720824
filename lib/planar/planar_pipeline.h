// The planar pipeline for one window: the one result type of the planar solver and its one entry point,
// used by `rigrecon-solve planar`, the reconstruction service (lib/reconstruct/solvers.h) and the plot tool.
//
//   observations --BuildPlanarProblem--> PlanarMotionProblem --SolvePlanarWindow--> PlanarResult
//   SolvePlanarWindow = closed form (planar_solver.h, docs/math.md §A)
//                       -> optional refinement (planar_refinement.h), from a warm start and/or the closed form
//                       -> acceptance: "accept only at the noise floor" (docs/math.md §C.5, below)
//   PlanarResult <-> `rigrecon.planar_result/1` JSON: planar_result_io.h.
//
// Acceptance rule (the only place it is written):
//   * a closed form with a structural status (rank deficiency, too few frames, ...) is returned as it is: a
//     refinement or a warm start would only hide that the window determines nothing;
//   * a closed form that is OK, or was judged not determined at this noise level (kTrigIllConditioned, with a
//     complete solution as a poor start), is refined when Options::refine: first from the warm start
//     (Options::initial), accepted when its RMS is at the noise floor (<= max_rms_to_noise * sqrt(2) sigma) and
//     not worse than the closed form; else from the closed form, kept when it does not increase the RMS;
//   * a kTrigIllConditioned closed form becomes OK only when its refinement reaches the noise floor.
//   A result carries a solution only when it is OK (never an absurd answer labelled otherwise).
//
// Camera models (Options::camera_model): kAffine is the above; kPerspective (docs/math.md §D.3) solves the window
// with lib/planar/perspective_solver.h (multi-start bundle adjustment; Options::intrinsics gives every camera's
// K and lens) or, with `refine` and a warm start whose cameras are perspective, by a bundle adjustment from the
// warm start alone (Options::refinement's iterations and tolerances, time_budget_ms), accepted when its RMS is
// at most Options::perspective_max_warm_rms_px and the motion is not degenerate (else the cold solve). Its statuses are judged in the perspective model. Each camera then carries its pose and intrinsics
// (PlanarCameraSolution::perspective) and, for the consumers of the affine model, P and rho of its affine
// approximation (PerspectiveAffineApproximation). Per-camera clock offsets shift each camera's observation
// times before BuildPlanarProblem matches frames (the problem's utimes are on the rig clock).
#pragma once

#include <optional>
#include <map>
#include <string>
#include <vector>

#include "camera/camera_model.h"
#include "io/observations.h"
#include "planar/perspective_solver.h"
#include "planar/planar_refinement.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

enum class PlanarCameraModel {
  kAffine,       // static affine cameras (the paper's model, docs/math.md §A.0)
  kPerspective,  // static calibrated perspective cameras with lens distortion (docs/math.md §D.3)
};
const char* CameraModelName(PlanarCameraModel model);  // "affine", "perspective"
std::optional<PlanarCameraModel> CameraModelFromName(const std::string& name);  // inverse; nullopt if unknown

// The model of a solve from the user's request "affine", "perspective" or "auto" (perspective when every camera
// that has frames in `obs` has K, else affine). Throws InputError for an unknown request, and for "perspective"
// when a camera lacks K (naming it).
PlanarCameraModel ChooseCameraModel(const std::string& requested, const io::Observations& obs);
// The intrinsics of the cameras of `obs` that have K, by camera id (the perspective model's Options::intrinsics).
std::map<std::string, camera::CameraModel> IntrinsicsOf(const io::Observations& obs);

struct PlanarPipelineOptions {
  PlanarCameraModel camera_model = PlanarCameraModel::kAffine;
  PlanarMotionOptions motion;      // closed form
  bool refine = false;             // nonlinear refinement after the closed form (docs/math.md §C.1)
  PlanarRefineOptions refinement;  // its settings (refinement.max_time_ms is replaced by the budget below)
  // Warm start of the refinement: cameras with their object points and a pose for every frame of the window
  // (matched by utime), in an axis frame (axis e3). Points it lacks are triangulated from the window. The
  // refined window comes out in its frame. Used only when `refine` and the closed form is not structurally
  // degenerate.
  std::optional<PlanarMotionSolution> initial;
  // Wall-clock budget of all refinements of one window, ms; 0 = none. Results then depend on the machine's
  // speed: live use only.
  double time_budget_ms = 0.0;

  // Perspective model only (camera_model == kPerspective): every camera's intrinsics by id (K, lens), the side of
  // the object tags' border square (m; > 0: tag-corner points "<tag>:<k>" give the metric scale, docs/math.md
  // §D.3), the solver's settings, and the acceptance of a warm-started bundle adjustment (px RMS).
  std::map<std::string, camera::CameraModel> intrinsics;
  double tag_size = 0.0;
  PerspectivePlanarOptions perspective;
  double perspective_max_warm_rms_px = 2.0;

  void Check() const;  // throws rigrecon::InputError naming the bad field
};

// The service's real-time settings (a refinement of at most 10 iterations, stopped at a relative cost change
// of 1e-6: from a close start that is 2-3 iterations, below what the pixel noise resolves).
PlanarPipelineOptions RealTimePipelineOptions();

// Where the published solution started from.
enum class PlanarRefinedFrom { kNotRefined, kClosedForm, kWarmStart };

// The one planar result: status, the solution (only when OK) and its diagnostics. JSON: planar_result_io.h.
// Per camera, with `rigrecon-solve planar --estimate-time-offsets` (lib/timesync, docs/formats.md): its clock minus
// the reference camera's and the 1-sigma, µs.
struct PlanarClockOffset {
  double offset_us = 0.0;
  double std_us = 0.0;
};

struct PlanarResult {
  PlanarCameraModel model = PlanarCameraModel::kAffine;  // the cameras of `solution` (perspective: each has
                                                         // PlanarCameraSolution::perspective)
  std::string units = "arbitrary";  // perspective: "m" when scaled by the tag size, else "arbitrary"; affine: the
                                    // solver's arbitrary unit (mean rho = 1 px per unit)
  PlanarMotionStatus status = PlanarMotionStatus::kNumericalFailure;
  std::string message;
  std::vector<PlanarAmbiguityEntry> ambiguities;
  PlanarMotionSolution solution;           // motion (utimes, angle, t), axis, plane_basis, cameras; empty unless OK
  double rms_px = 0.0;                     // px: of the published solution (refined when refined)
  double rms_closed_form_px = 0.0;         // px: of the closed form
  std::vector<double> singular_values;     // of W, px, largest first
  double trig_conditioning = 0.0;          // docs/math.md §A.2 / §C.1
  std::vector<std::string> dropped_points; // ids dropped by BuildPlanarProblem (sorted, unique)
  double solve_time_ms = 0.0;              // wall clock: closed form + refinements
  std::map<std::string, PlanarClockOffset> clock_offsets;  // by camera id; empty unless offsets were estimated

  // Diagnostics (not in the JSON). Counts of the observations given and used (after BuildPlanarProblem dropped
  // frames not every camera has and points missing from a frame): see AttachProblemBuild.
  int num_frames_given = 0, num_frames_used = 0;
  int num_points_given = 0, num_points_used = 0;  // (camera, point) pairs
  PlanarMotionSummary closed_form;
  std::optional<PlanarRefineSummary> refinement;  // of the published refinement, or of the last one tried
  std::optional<PerspectivePlanarSummary> perspective;     // perspective model: the cold solve's summary
  std::optional<PerspectiveRefineReport> perspective_warm;  // perspective model: the warm-started adjustment
  PlanarRefinedFrom refined_from = PlanarRefinedFrom::kNotRefined;

  bool ok() const { return status == PlanarMotionStatus::kOk; }
  std::string BriefReport() const;  // one line: status, F/K/N, RMS, time
  // AmbiguityName(kind), with ":<camera id>" appended for per-camera entries (the JSON / message spelling).
  std::vector<std::string> AmbiguityStrings() const;
};

// Solve -> optional refinement -> acceptance (see the top of this file). Never throws for any data (real-time
// path); options must have passed Check().
PlanarResult SolvePlanarWindow(const PlanarMotionProblem& problem, const PlanarPipelineOptions& options);

// A result without a solution, for a window that never reached the solver (e.g. kNoObservations).
PlanarResult FailedPlanarResult(PlanarMotionStatus status, std::string message);

// Observations -> problem: frames matched across cameras by identical utime (only utimes every camera has are
// used); a point missing from any used frame of its camera is dropped (listed in `dropped` as its id, in
// `dropped_detail` as "camera/id"); cameras left without points are dropped.
struct PlanarProblemBuild {
  bool ok = false;
  std::string message;                      // why not ok: inconsistent input (duplicate camera/utime, nothing left)
  PlanarMotionProblem problem;
  std::vector<std::string> dropped;         // point ids (sorted, unique)
  std::vector<std::string> dropped_detail;  // "camera/id"
  int num_frames_given = 0, num_frames_used = 0;  // distinct utimes in the observations / used
  int num_points_given = 0, num_points_used = 0;  // (camera, point) pairs
};
PlanarProblemBuild BuildPlanarProblem(const io::Observations& obs);  // never throws
// Observations -> problem -> result: the build's dropped points and given/used counts into the result.
void AttachProblemBuild(const PlanarProblemBuild& build, PlanarResult* result);
// The warm start in the problem's layout: every camera must be in `initial` and every frame must have a pose;
// points `initial` lacks are triangulated from the window with its camera and the frames' poses
// (x_f = C (R(alpha_f) s + (t_f, 0)) + b is linear in s: 2F equations, 3 unknowns). False when incomplete.
bool WarmStartSolution(const PlanarMotionProblem& problem, const PlanarMotionSolution& initial,
                       PlanarMotionSolution* out);

// The affine approximation of a perspective camera (docs/math.md §D.3): the first-order expansion of
// u(X) = K distort(X_c[0:2] / X_c[2]) about the point X0 on its optical axis at depth `depth` (rig units, > 0):
// P[:, :3] = du/dX_rig (2x3), P[:, 3] = u(X0) - P[:, :3] X0, rho = the RMS singular value of P[:, :3] (the
// scaled-orthographic rho when P is one). Writes camera->P and camera->rho; needs camera->perspective.
void PerspectiveAffineApproximation(double depth, PlanarCameraSolution* camera);

}  // namespace rigrecon::planar
