#include "reconstruct/trajectory.h"

#include <algorithm>
#include <cmath>

namespace rigrecon::reconstruct {

void Trajectory::Extend(const std::deque<sync::SyncedFrame>& history, const RigModel& rig,
                        const std::vector<std::string>& camera_ids) {
  for (const sync::SyncedFrame& f : history) {
    if (f.utime <= until_utime_) continue;
    until_utime_ = f.utime;
    auto pose = PoseFromCameras(rig, camera_ids, f.points, f.utime);
    if (!pose) continue;
    sq_sum_ += pose->rms_px * pose->rms_px * pose->num_points;
    observations_ += pose->num_points;
    poses_.push_back(*pose);
    if (max_frames_ > 0 && static_cast<int64_t>(poses_.size()) > 2 * max_frames_) {
      poses_.erase(poses_.begin(), poses_.end() - max_frames_);
    }
  }
}

int Trajectory::Repose(const std::deque<sync::SyncedFrame>& history, const RigModel& rig,
                       const std::vector<std::string>& camera_ids) {
  int replaced = 0;
  auto p = poses_.begin();  // both ascending in utime
  for (const sync::SyncedFrame& f : history) {
    while (p != poses_.end() && p->utime < f.utime) ++p;
    if (p == poses_.end()) break;
    if (p->utime != f.utime) continue;
    const auto pose = PoseFromCameras(rig, camera_ids, f.points, f.utime);
    if (!pose) continue;
    sq_sum_ += pose->rms_px * pose->rms_px * pose->num_points - p->rms_px * p->rms_px * p->num_points;
    observations_ += pose->num_points - p->num_points;
    *p = *pose;
    ++replaced;
  }
  return replaced;
}

double Trajectory::rms_px() const {
  return observations_ > 0 ? std::sqrt(std::max(0.0, sq_sum_) / static_cast<double>(observations_)) : 0.0;
}

}  // namespace rigrecon::reconstruct
