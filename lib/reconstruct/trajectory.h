// The published trajectory (docs/architecture.md §1, stage 6): one pose per synchronised frame, computed from
// the accumulated rig estimate's cameras (PoseFromCameras, continuity.h), so it is continuous in one fixed rig
// frame and needs no solver per frame. Frames get their pose once, with the estimate of their time; when a window
// replaces the estimate (re-anchor) the Reconstructor starts a new Trajectory from the history (poses of the old
// estimate are in another frame, and may be far off). At the end of a run (Reconstructor::Finish) the frames the
// history still holds are posed again with the final estimate (Repose): the first windows of a run carry the
// largest errors, and their frames' poses kept them (table rig, seed 2, 20 s: trajectory error 3.5 -> 0.6 mm).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "reconstruct/continuity.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

class Trajectory {
 public:
  // `max_frames` > 0 bounds the memory: beyond 2 x max_frames the oldest are dropped down to max_frames.
  // 0 keeps every pose (about 50 B per synchronised frame).
  explicit Trajectory(int64_t max_frames = 0) : max_frames_(max_frames) {}

  // Poses for the frames of `history` newer than the newest frame already considered.
  void Extend(const std::deque<sync::SyncedFrame>& history, const RigModel& rig,
              const std::vector<std::string>& camera_ids);

  // Poses again, with `rig`, the frames of `history` that have a pose (same utime); frames older than the
  // history, and those whose new pose fails (PoseFromCameras: fewer than 3 points), keep theirs. rms_px() then
  // counts the new poses in place of the old. Returns the number of poses replaced.
  int Repose(const std::deque<sync::SyncedFrame>& history, const RigModel& rig,
             const std::vector<std::string>& camera_ids);

  const std::vector<FramePose>& poses() const { return poses_; }
  // Reprojection RMS over every pose ever computed (px; 0 before the first).
  double rms_px() const;

 private:
  int64_t max_frames_;
  std::vector<FramePose> poses_;
  int64_t until_utime_ = 0;  // rig utime of the newest frame considered
  double sq_sum_ = 0;
  int64_t observations_ = 0;
};

}  // namespace rigrecon::reconstruct
