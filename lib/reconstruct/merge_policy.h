// The merge gate of the reconstruction service (docs/architecture.md §1, stage 5): what happens to an OK
// window's solution once it is aligned to the accumulated rig estimate (continuity.h, planar::AlignToReference, docs/math.md §A.9).
// DecideMerge is a pure function returning the decision; ApplyMerge carries it out on the estimate.
//
// The policy, in order (thresholds from the rig YAML reconstruct.*, docs/formats.md):
//   1. reprojection RMS > merge_max_rms_px                 -> kRejectRms: published (aligned if possible), not merged
//   2. no rig estimate yet                                 -> kFirst: the window defines the rig frame
//   3. the window does not align to the estimate           -> kNotAligned: published in its own gauge
//   4. estimate RMS > reanchor_min_rig_rms_px and window RMS < reanchor_rms_ratio x estimate RMS
//                                                          -> kReanchor: the (aligned) window replaces the estimate
//                                                             (e.g. the first windows, before the motion spanned
//                                                             the subspace), in the same rig frame
//   5. >= merge_min_windows_for_gate windows merged and the aligned cameras differ by more than
//      merge_max_camera_rel (relative)                     -> kRejectCameras: published, not merged
//   6. otherwise                                           -> kMerge: running mean into the estimate
// and after the decision, in Reconstructor (stateful, camera_gate.h): a camera whose residual jumped far above
// its own recent level turns a merging decision into kRejectCameraJump (published, not merged), see
// GateCameraJump below.
#pragma once

#include <set>
#include <string>

#include "planar/planar_pipeline.h"
#include "reconstruct/continuity.h"

namespace rigrecon::reconstruct {

struct MergePolicy {
  double max_rms_px = 5.0;             // px, > 0
  double max_camera_rel = 0.3;         // relative Frobenius difference of the aligned cameras, > 0
  int min_windows_for_gate = 3;        // the camera gate applies once this many windows are merged, >= 0
  double reanchor_rms_ratio = 0.25;    // in [0, 1): 0 = never re-anchor
  double reanchor_min_rig_rms_px = 0.2;// px, >= 0: an estimate at the noise floor is never replaced
};

// The accumulated rig estimate and the running mean of the RMS of the windows it was built from.
struct AccumulatedRig {
  RigModel model;
  double rms_px = 0;
};

enum class MergeAction { kFirst, kMerge, kReanchor, kRejectRms, kNotAligned, kRejectCameras, kRejectCameraJump };
const char* MergeActionName(MergeAction action);  // "first", "merge", ...

struct MergeDecision {
  MergeAction action = MergeAction::kRejectRms;
  planar::PlanarResult published;  // the window as published: in the rig frame when it aligned, else its own gauge
  double window_rms_px = 0;
  std::string note;          // appended to the published message ("" for kFirst and kMerge)
  bool merges() const {
    return action == MergeAction::kFirst || action == MergeAction::kMerge || action == MergeAction::kReanchor;
  }
};

// `window`: an OK result whose solution is in its axis frame (planar::ToAxisFrame). Reads `rig`, changes nothing.
MergeDecision DecideMerge(const planar::PlanarResult& window, const AccumulatedRig& rig, const MergePolicy& policy);
// Carries out a decision: kFirst and kMerge merge `published` (running mean), kReanchor replaces the estimate
// by it (the count of merged windows continues); the rejections leave `rig` unchanged.
void ApplyMerge(const MergeDecision& decision, AccumulatedRig* rig);
// The per-camera residual gate's verdict on a decision (issue 14 item 9: forged or duplicated detections, a
// bumped camera): when `jumped` (the cameras CameraResidualGate::Judge left out) is not empty, a merging decision
// becomes kRejectCameraJump with a note naming them. The window's motion was fitted with those cameras, so no
// camera of it enters the estimate; the published window keeps its gauge and content.
void GateCameraJump(const std::set<std::string>& jumped, MergeDecision* decision);

}  // namespace rigrecon::reconstruct
