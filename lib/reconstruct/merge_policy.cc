#include "reconstruct/merge_policy.h"

#include "common/check.h"

namespace rigrecon::reconstruct {

const char* MergeActionName(MergeAction action) {
  switch (action) {
    case MergeAction::kFirst: return "first";
    case MergeAction::kMerge: return "merge";
    case MergeAction::kReanchor: return "reanchor";
    case MergeAction::kRejectRms: return "reject_rms";
    case MergeAction::kNotAligned: return "not_aligned";
    case MergeAction::kRejectCameras: return "reject_cameras";
    case MergeAction::kRejectCameraJump: return "reject_camera_jump";
  }
  return "?";
}

namespace {
// The window in the reference (rig) frame.
planar::PlanarResult Aligned(const planar::PlanarResult& window, const planar::PlanarAlignment& al) {
  planar::PlanarResult a = window;
  planar::ApplyGauge(al.gauge, &a.solution);
  return a;
}
}  // namespace

MergeDecision DecideMerge(const planar::PlanarResult& window, const AccumulatedRig& rig, const MergePolicy& policy) {
  MergeDecision d;
  d.window_rms_px = window.rms_px;
  d.published = window;
  if (window.rms_px > policy.max_rms_px) {
    d.action = MergeAction::kRejectRms;
    d.note = "not merged: reprojection RMS " + std::to_string(window.rms_px) + " px > " +
             std::to_string(policy.max_rms_px);
    if (!rig.model.empty()) {
      const planar::PlanarAlignment al = planar::AlignToReference(window.solution, rig.model.cameras);
      if (al.ok) d.published = Aligned(window, al);
    }
    return d;
  }
  if (rig.model.empty()) {
    d.action = MergeAction::kFirst;
    return d;
  }
  const planar::PlanarAlignment al = planar::AlignToReference(window.solution, rig.model.cameras);
  if (!al.ok) {
    d.action = MergeAction::kNotAligned;
    d.note = "window not aligned to the rig estimate (" + al.message + "); published in its own gauge";
    return d;
  }
  d.published = Aligned(window, al);
  if (rig.rms_px > policy.reanchor_min_rig_rms_px && window.rms_px < policy.reanchor_rms_ratio * rig.rms_px) {
    d.action = MergeAction::kReanchor;
    d.note = "replaced the rig estimate (RMS " + std::to_string(window.rms_px) + " px)";
  } else if (rig.model.windows_merged >= policy.min_windows_for_gate && al.camera_rel_error > policy.max_camera_rel) {
    d.action = MergeAction::kRejectCameras;
    d.note = "not merged: cameras differ from the rig estimate by " + std::to_string(al.camera_rel_error);
  } else {
    d.action = MergeAction::kMerge;
  }
  return d;
}

void ApplyMerge(const MergeDecision& d, AccumulatedRig* rig) {
  RIGRECON_CHECK(rig != nullptr);
  switch (d.action) {
    case MergeAction::kFirst:
      MergeIntoRig(d.published.solution, &rig->model);
      rig->rms_px = d.window_rms_px;
      return;
    case MergeAction::kMerge: {
      const int n = rig->model.windows_merged;
      MergeIntoRig(d.published.solution, &rig->model);
      rig->rms_px = (rig->rms_px * n + d.window_rms_px) / (n + 1);
      return;
    }
    case MergeAction::kReanchor: {
      const int merged = rig->model.windows_merged;
      rig->model = RigModel{};
      MergeIntoRig(d.published.solution, &rig->model);
      rig->model.windows_merged = merged + 1;
      rig->rms_px = d.window_rms_px;
      return;
    }
    case MergeAction::kRejectRms:
    case MergeAction::kNotAligned:
    case MergeAction::kRejectCameras:
    case MergeAction::kRejectCameraJump:
      return;
  }
}

void GateCameraJump(const std::set<std::string>& jumped, MergeDecision* decision) {
  if (jumped.empty() || !decision->merges()) return;
  std::string names;
  for (const std::string& id : jumped) names += (names.empty() ? "" : ", ") + id;
  decision->action = MergeAction::kRejectCameraJump;
  decision->note = "not merged: reprojection residual of " + names + " jumped above its recent level";
}

}  // namespace rigrecon::reconstruct
