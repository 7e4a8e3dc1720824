// Per-camera residual gating for the merge into the rig estimate (issue 14 item 9; SECURITY.md "Live
// results"). A camera whose reprojection residual in a window jumps far above its own recent level (forged or
// duplicated detections, a bumped camera) must not pull the accumulated rig estimate: the window is not merged
// (its motion was fitted with that camera, so no camera of it is trusted), and merging resumes as soon as the
// camera's residuals are back at their level.
//
// Wired in Reconstructor::CompletePlanar: after a window solve, gate.Judge(PerCameraRmsPx(window, obs)); a
// non-empty verdict turns the merge decision into kRejectCameraJump (merge_policy.h GateCameraJump) and the
// gated cameras are counted in reconstruct_status_t's rejects as "camera_residual_jump".
#pragma once

#include <deque>
#include <map>
#include <set>
#include <string>

#include "io/observations.h"
#include "planar/planar_solver.h"

namespace rigrecon::reconstruct {

// RMS (px) over every observed point of each camera: x = P (R(axis, angle_f) s + plane_basis t_f, 1), the
// affine motion model of planar::PlanarMotionSolution (docs/math.md §A.0). Points the estimate does not know are skipped; a camera
// without any point is absent from the result.
std::map<std::string, double> PerCameraRmsPx(const planar::PlanarMotionSolution& estimate, const io::Observations& obs);

class CameraResidualGate {
 public:
  struct Options {
    double jump_factor = 2.5;  // gated when rms > jump_factor * (median of its recent accepted rms) ...
    double floor_px = 2.0;     // ... and rms > floor_px (noise-level windows are never gated)
    std::size_t history = 20;  // accepted windows remembered per camera
  };
  CameraResidualGate() = default;
  explicit CameraResidualGate(Options options) : options_(options) {}

  // The cameras of this window to leave out of the merge; the others' rms join their history. A non-finite
  // rms is always gated.
  std::set<std::string> Judge(const std::map<std::string, double>& rms_px);
  int64_t gated() const { return gated_; }

 private:
  Options options_;
  std::map<std::string, std::deque<double>> recent_;
  int64_t gated_ = 0;
};

}  // namespace rigrecon::reconstruct
