#include "reconstruct/trajectory.h"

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

double Trajectory::rms_px() const {
  return observations_ > 0 ? std::sqrt(sq_sum_ / static_cast<double>(observations_)) : 0.0;
}

}  // namespace rigrecon::reconstruct
