// Continuity of the sliding-window solutions (docs/architecture.md §1 stage 5, docs/math.md §A.9).
//
// Each window's planar solution is defined only up to the gauge group of docs/math.md §A.9: a world similarity that
// keeps the axis (scale sig > 0, rotation phi about the axis, in-plane reflection eps = +-1 (the factorization
// cannot tell the sense of rotation), in-plane shift d_P), an object-frame rotation psi about the axis and
// in-plane shift d_S, and per camera k a shift gamma_k of its points along the axis. The cameras are static,
// so the service keeps one accumulated rig estimate (cameras and their object points, in one fixed rig frame
// with axis e3) and maps every new window onto it:
//
//   world:  X_rig = G3 X_win + (d_P, 0),  G3 = blkdiag(M, sig),  M = sig R(phi) diag(1, eps)   (3x3, 2x2)
//           cameras C_win = C_rig G3, b_win = b_rig + C_rig (d_P, 0) + C_rig e3 gamma_k        (C = P[:, 0:3])
//   object: s_rig = R(psi) G3 s_win + (d_S, gamma_k)
//   motion: angle_rig = eps angle_win - psi,  t_rig = M t_win + d_P - R(angle_rig) d_S          (docs/math.md §A.9)
//
// Estimation, all linear least squares in closed form: (1) (p, q) = sig (cos phi, sin phi) from the planar
// columns of every common camera, Pi_win = Pi_rig M, for eps = +1 and -1, keeping the smaller residual;
// (2) d_P and gamma_k from the cameras' offsets b and the heights of the common points (weighted by rho so
// both are in pixels); (3) psi, d_S by 2-D Procrustes of the common object points. The accumulated estimate
// is then updated as the running mean of the aligned windows, so the cameras improve as data accumulate.
//
// Then every synchronised frame's pose is estimated from the accumulated cameras and points
// (PoseFromCameras): with R(angle) s = cos(angle) (s1, s2, 0) + sin(angle) (-s2, s1, 0) + (0, 0, s3) the
// projection x = C (R s + (t, 0)) + b is linear in (cos, sin, t1, t2) (2 equations per observed point), solved
// by LS, then refined by Gauss-Newton on (angle, t1, t2). So the published trajectory is continuous in one
// fixed rig frame, covers every synchronised frame (not only the keyframes) and needs no solver per frame.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "reconstruct/solvers.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

// Rotates a solution into its axis frame (axis e3, plane basis [e1 e2]) with U = [V^T; a^T]:
// X' = U X, s' = U s, C' = C U^T. Angles and t are unchanged.
void ToAxisFrame(PlanarEstimate* estimate);

struct RigAlignment {
  bool ok = false;
  std::string message;                  // why not ok
  double sigma = 1;                     // scale
  double phi = 0;                       // rad, world rotation about the axis
  int eps = 1;                          // +1 or -1 (in-plane reflection)
  Eigen::Vector2d d_P = Eigen::Vector2d::Zero();
  double psi = 0;                       // rad, object-frame rotation
  Eigen::Vector2d d_S = Eigen::Vector2d::Zero();
  std::map<std::string, double> gamma;  // per camera: point shift along the axis (rig units)
  double camera_rel_error = 0;          // max_k ||C_k' - C_k,rig||_F / ||C_k,rig||_F after alignment
  int common_cameras = 0;
  int common_points = 0;
};

// The accumulated rig estimate: static cameras and their object points, axis e3, plane basis [e1 e2].
struct RigModel {
  std::map<std::string, PlanarCamera> cameras;
  std::map<std::string, int> camera_weight;                  // windows merged per camera
  std::map<std::string, std::map<std::string, int>> point_weight;  // per camera, per point
  int windows_merged = 0;

  bool empty() const { return cameras.empty(); }
};

// Both in the axis frame (ToAxisFrame). Needs at least one common camera with an invertible planar part.
RigAlignment AlignToRig(const PlanarEstimate& window, const RigModel& rig);
// The window expressed in the rig frame (cameras, points, angles and t).
PlanarEstimate ApplyAlignment(const PlanarEstimate& window, const RigAlignment& alignment);
// Running mean of the aligned window into the model (weights capped at `max_weight` so the estimate keeps
// tracking slow changes). The first window defines the rig frame.
void MergeIntoRig(const PlanarEstimate& aligned, RigModel* rig, int max_weight = 1000);

struct FramePose {
  int64_t utime = 0;   // µs, rig clock
  double angle = 0;    // rad
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double rms_px = 0;   // reprojection RMS of this frame's points
  int num_points = 0;  // observations used
};

// `observations[k]` are the points seen by camera `camera_ids[k]`. Needs >= 3 observed points with known
// object coordinates (6 equations for 4 unknowns); nullopt otherwise or if the system is singular.
std::optional<FramePose> PoseFromCameras(const RigModel& rig, const std::vector<std::string>& camera_ids,
                                         const std::vector<sync::PointMap>& observations, int64_t utime);

}  // namespace rigrecon::reconstruct
