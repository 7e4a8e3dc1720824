// Planar-motion reconstruction with perspective cameras (docs/math.md §D.1): static calibrated cameras (pinhole K
// plus lens distortion) watch a rigid object moving on a plane; no point correspondences between cameras (each
// camera tracks its own points, any ids). Beyond Angst & Pollefeys (ECCV 2010), whose affine closed form
// (planar_solver.h, docs/math.md §A) is exact only for far, narrow cameras; here it only seeds the solve.
//
// Model (frames: rig = world, z along the rotation axis a = e3, plane basis V = [e1 e2]; object frame = rig frame
// at frame 0). Image of object point s (object frame) of camera k at frame f:
//   X   = R(e3, alpha_f) s + (t_f, 0)                      rig frame
//   X_c = T_camera_rig_k X                                   camera optical frame (x right, y down, z forward)
//   u   = K_k distort_k(X_c[0:2] / X_c[2])                   pixels
//
// Pipeline (docs/math.md §D.1):
//   1. undistort every pixel to normalised pinhole coordinates (x = K^-1 u, lens inverted);
//   2. affine closed form (§A) on them, for several starts: both global reflections of its solution (the
//      affine model cannot tell the sense of rotation; the perspective model can), each converted to a
//      perspective rig (the scaled-orthographic camera's depth 1/rho placed in front of its points);
//      and, when every camera sees a complete tag, a start from the tags' poses (perspective_tag_start.h:
//      homography + Gauss-Newton pose per tag and frame, the axis and angles per camera, one linear fit for the
//      rest; no affine model, so not caught in the affine starts' local minima);
//   3. perspective bundle adjustment (Ceres, residual in pixels, exactly planar motion) from every start that
//      has all points in front of their cameras; the lowest cost wins;
//   4. the gauge (below) applied; metric scale from tag corners when the tag size is known;
//   5. degeneracy judged on the perspective estimate.
//
// Gauge (7 + K freedoms; docs/math.md §D.1): the rig frame's rotation about a and its origin in the plane, the
// object frame relative to the rig frame (rotation about a, planar translation), one global scale, and per
// camera a translation h_k along a of the camera together with its points (R(a, alpha)(s + h a) = R s + h a:
// invisible without correspondences, reported as axis_translation_per_camera). Output convention:
//   * object frame = rig frame at frame 0: alpha_0 = 0, t_0 = 0;
//   * rig origin (in the plane) at the planar centroid of all object points, height 0 at each camera's own
//     point centroid;
//   * rig x axis: camera 0's optical axis projected onto the plane (its image x axis when it looks along a);
//   * scale: metres when `tag_size` > 0 and some camera sees two corners of one tag ("<tag>:<k>", k = 0..3, the
//     tag's border square of side tag_size); else the mean distance of the camera centres from the rig origin
//     is 1 (units "arbitrary").
// There is no reflection gauge: the mirror image puts points behind the cameras (rejected by cheirality).
//
// Real-time use: SolvePerspectivePlanarMotion never throws for any data (Options::Check() throws for bad options).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

struct PerspectivePlanarProblem {
  PlanarMotionProblem observations;                // pixels, F frames, K cameras (the affine solver's layout)
  std::vector<camera::CameraModel> intrinsics;     // K, lens distortion; same order as observations.cameras
  double tag_size = 0.0;                           // m, > 0: points "<tag>:<k>" are corners of squares this big
};

struct PerspectivePlanarOptions {
  // Bundle adjustment (Levenberg-Marquardt, Ceres).
  int max_iterations = 100;            // >= 1, for the final solve
  int start_iterations = 20;           // >= 1, per start before the best start is chosen (then continued)
  double function_tolerance = 1e-12;   // > 0
  double parameter_tolerance = 1e-12;  // > 0
  int num_threads = 1;                 // >= 1
  double max_time_ms = 0.0;            // wall-clock limit of each Ceres solve, ms; 0 = none (live budget only)
  bool try_reflections = true;         // both global reflections of the affine start (docs/math.md §D.1)
  bool try_tag_start = true;           // also start from the tags' poses when every camera sees a whole tag
                                       // (perspective_tag_start.h, docs/math.md §D.3)

  // Degeneracy on the perspective estimate (docs/math.md §D.1): the object does not rotate when every frame's
  // angle stays within this of frame 0's (rad).
  double min_rotation_rad = 0.5 * M_PI / 180.0;
  // Rotation about a fixed point of the object (turntable / driving on a circle): the translation is explained
  // by t_f = c - R(alpha_f) s0 to within this fraction of its RMS spread. In [0, 1).
  double min_free_translation = 1e-3;

  void Check() const;  // throws rigrecon::InputError naming the bad field
};

struct PerspectiveCameraSolution {
  std::string id;
  Eigen::Matrix4d T_camera_rig = Eigen::Matrix4d::Identity();  // rig-frame points -> camera optical frame
  std::vector<std::string> point_ids;                          // N_k
  Eigen::Matrix3Xd points;                                     // 3 x N_k, object frame
};

struct PerspectivePlanarSolution : PlanarTrajectory {
  std::vector<PerspectiveCameraSolution> cameras;  // same order as the problem
  std::string units = "arbitrary";                 // "m" when scaled by the tag size
};

struct PerspectivePlanarSummary {
  PlanarMotionStatus status = PlanarMotionStatus::kNumericalFailure;
  std::string message;
  std::vector<PlanarAmbiguityEntry> ambiguities;
  bool has_solution = false;  // a complete solution was written (status OK)

  int num_frames = 0, num_cameras = 0, num_points = 0;
  int starts_tried = 0;       // starts: affine ones converted to a perspective rig, and the tag-pose start
  int starts_converged = 0;   // of those, refined with every point in front of its cameras
  int best_start = -1;
  int tag_start = -1;         // index of the tag-pose start among the starts (-1: not possible)
  int cameras_repaired = 0;          // cameras re-seeded out of a local minimum of their own
  std::vector<double> start_rms_px;  // RMS after the start's first iterations (inf: rejected)
  double initial_rms_px = 0.0;       // best start, before refinement
  double rms_px = 0.0;               // sqrt(sum of squared pixel residuals / (2 F sum N_k)) * sqrt(2): RMS 2-D error
  double affine_rms_px = 0.0;        // the affine closed form's RMS in normalised units times mean fx (diagnostic)
  double metric_scale_residual = 0.0;  // RMS relative deviation of the tag edges from tag_size (units "m")
  int iterations = 0;
  double init_ms = 0.0, refine_ms = 0.0, total_ms = 0.0;
  std::string BriefReport() const;
  bool IsOk() const { return status == PlanarMotionStatus::kOk; }
};

bool SolvePerspectivePlanarMotion(const PerspectivePlanarProblem& problem, const PerspectivePlanarOptions& options,
                                  PerspectivePlanarSolution* solution, PerspectivePlanarSummary* summary);

// Bundle adjustment of `solution` (its layout must match the problem) with the gauge held explicitly; the output
// gauge is not applied (ApplyPerspectiveGauge does that). Used by the solver and, from the true parameters, by the tests (the ML reference). Returns
// false when Ceres fails or a point leaves the front of its camera. `rms_px` (optional): final RMS.
struct PerspectiveRefineReport {
  bool success = false;
  double initial_rms_px = 0.0, final_rms_px = 0.0;
  int iterations = 0;
  double time_ms = 0.0;
  std::string message;
  // Ceres' Schur structure "row,e,f" used by the linear solver ("2,3,3": the fixed-size kernels; a "d" is a
  // dynamic size, the slow path). A diagnostic that the gauge kept every block 3-dimensional (docs/math.md §D.1).
  std::string schur_structure;
};
bool RefinePerspectivePlanarMotion(const PerspectivePlanarProblem& problem, const PerspectivePlanarOptions& options,
                                   int max_iterations, PerspectivePlanarSolution* solution,
                                   PerspectiveRefineReport* report);

// Applies the output gauge (header comment) to a solution in any gauge; images are unchanged (up to rounding).
// `tag_size` > 0 scales to metres where tag edges exist (sets units = "m"); returns the RMS relative tag-edge
// deviation in *edge_residual (optional).
void ApplyPerspectiveGauge(double tag_size, PerspectivePlanarSolution* solution, double* edge_residual = nullptr);

// Pixels of camera k in the problem's layout (F x 2 N_k), and the RMS 2-D reprojection error over all cameras.
Eigen::MatrixXd ReprojectPerspectiveCamera(const PerspectivePlanarSolution& solution,
                                           const camera::CameraModel& intrinsics, int camera_index);
double PerspectiveReprojectionRms(const PerspectivePlanarProblem& problem, const PerspectivePlanarSolution& solution);

// Step 1 of the solver: every pixel undistorted to normalised pinhole coordinates (x = K^-1 u, lens inverted by
// camera::Undistorter), same layout. False (reason in *why, naming the camera) for a pixel outside the invertible
// part of the lens model.
bool UndistortTracks(const PerspectivePlanarProblem& problem, PlanarMotionProblem* normalised, std::string* why);

// Degeneracy judged on a perspective estimate in the output gauge (docs/math.md §D.3): kNoRotation when every
// |alpha_f| < options.min_rotation_rad, kRotationWithoutFreeTranslation when t_f = c - R(alpha_f) s0 explains the
// translations to within options.min_free_translation of their spread. True (status kOk) otherwise.
bool JudgePerspectiveMotion(const PerspectivePlanarSolution& solution, const PerspectivePlanarOptions& options,
                            PlanarMotionStatus* status, std::string* message);

// Smallest depth X_c[2] of any point of any camera at any frame (> 0 for a valid solution).
double MinimumDepth(const PerspectivePlanarSolution& solution);

}  // namespace rigrecon::planar
