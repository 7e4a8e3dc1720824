// Gauge of the planar-motion reconstruction and its alignment (docs/math.md §A.9).
//
// Image-preserving transformations of a solution (axis frame: a = e3, V = [e1 e2]; both solutions are first
// expressed in their own axis frame U = [V^T; a^T]):
//   object frame  s' = (A_S sigma + d_S, sig eps_k z + beta_k)   A_S = (p I + q J) diag(1, eps), sig = |(p, q)|
//   world frame   X' = (A_P x + d_P, sig eps_k z + beta_k)       A_P = R(phi) A_S
//   motion        alpha' = phi + eps alpha,   t' = A_P t + d_P - R(alpha') d_S
//   cameras       C' = C G3^-1, G3 = blkdiag(A_P, sig eps_k);  b' = b - C' (d_P, beta_k)
//   perspective   (PlanarCameraSolution::perspective, docs/math.md §D.3; only eps = eps_k = 1, A_P = sig Rz)
//                 T_camera_rig' = [R Rz^T, sig t - R Rz^T (d_P, beta_k)] (the optical frame scales with the rig;
//                 images unchanged); a mirror gauge drops the perspective part (no perspective counterpart)
// eps = -1 is the global mirror (sense of rotation), eps_k / beta_k the per-camera mirror through the plane and
// shift along the axis.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "planar/planar_solver.h"

namespace rigrecon::planar {

struct PlanarGauge {
  int eps = 1;
  double phi = 0.0;
  Eigen::Matrix2d A_S = Eigen::Matrix2d::Identity();
  Eigen::Vector2d d_S = Eigen::Vector2d::Zero();
  Eigen::Vector2d d_P = Eigen::Vector2d::Zero();
  std::vector<int> eps_k;       // per camera of the solution it is applied to (+-1)
  std::vector<double> beta_k;   // per camera, world units of the target
  double Scale() const;         // sig
};

// Applies the gauge to every part of the solution (motion, cameras, points). The result reprojects exactly as
// the input did. The solution's axis/plane_basis must be e3 / [e1 e2] (the solver's output frame).
void ApplyGauge(const PlanarGauge& gauge, PlanarMotionSolution* solution);

// Rewrites a solution with any axis / plane_basis in the canonical axis frame (a = e3, V = [e1 e2]).
PlanarMotionSolution ToAxisFrame(const PlanarMotionSolution& solution);

struct PlanarErrors {
  bool valid = false;
  std::string message;          // why not valid
  int eps = 1;
  double scale = 1.0;           // sig
  double angle_max_rad = 0.0;   // max_f |alpha_est,f - alpha_gt,f| after alignment
  double angle_rms_rad = 0.0;
  double t_rel = 0.0;           // RMS translation error / RMS spread of t_gt
  double points_rel = 0.0;      // RMS 3-D point error / RMS spread of the GT points
  double camera_rel = 0.0;      // max_k ||C_gt - C_e G3^-1|| / ||C_gt||  (C = P[:, :3])
  double camera_translation_rel = 0.0;  // max_k |b_gt - b_e'| / (||C_gt||_2 * spread of GT points)
  int num_frames = 0, num_points = 0, num_cameras = 0;  // matched
};

// Scores `estimate` against `truth` (A.9): frames matched by utime, cameras by id, points by (camera, id) --
// a truth camera without the id looks it up in any truth camera's points. Tries eps = +-1 and keeps the one with
// the smaller total error. `aligned` (optional) receives the estimate after alignment.
PlanarErrors EvaluatePlanarSolution(const PlanarMotionSolution& estimate, const PlanarMotionSolution& truth,
                                    PlanarMotionSolution* aligned = nullptr);

// Sliding windows (the service's continuity, real-time path, no exceptions): the gauge that maps `window` onto
// a reference set of static cameras with their object points (the accumulated rig estimate), both in an axis
// frame (ToAxisFrame). Closed-form linear least squares: (1) the world similarity (p, q) = sig (cos phi,
// sin phi) and eps from the planar columns of every common camera, Pi_win = Pi_ref M, M = (p I + q J)
// diag(1, eps), keeping the eps with the smaller residual; (2) d_P and the per-camera axis shifts beta_k from
// the cameras' offsets b and the heights of the common points (weighted by rho, so both are in pixels); (3) the
// object rotation psi and d_S by 2-D Procrustes of the common points. The per-camera mirror eps_k stays +1 (the
// solver resolves the axis sign). Needs >= 1 common camera (by id) and >= 1 common point (camera id, point id).
// When every common camera has its perspective part on both sides (docs/math.md §D.3), (1) and (2) use the camera
// poses instead (the affine approximations depend on each window's depths): the yaw closest to
// sum_k R_ref^T R_win, then sig and d_P from the planar camera centres, beta_k from their heights (eps = +1);
// camera_rel_error is then the larger of each camera's rotation difference (rad) and its centre's distance
// relative to the reference centre's distance from the rig origin.
struct PlanarAlignment {
  bool ok = false;
  std::string message;          // why not ok
  PlanarGauge gauge;            // window -> reference: ApplyGauge(gauge, &window)
  double camera_rel_error = 0;  // max_k ||C_k G3^-1 - C_k,ref||_F / ||C_k,ref||_F after alignment
  int common_cameras = 0;
  int common_points = 0;
};
PlanarAlignment AlignToReference(const PlanarMotionSolution& window,
                                 const std::map<std::string, PlanarCameraSolution>& reference);

}  // namespace rigrecon::planar
