#include "bus/tag_frame_validator.h"

#include <cmath>

namespace rigrecon::bus {

TagFrameValidator::TagFrameValidator(TagFrameLimits limits, ChannelNames names, std::function<int64_t()> clock)
    : limits_(std::move(limits)), names_(std::move(names)), clock_(std::move(clock)) {}

RejectReason TagFrameValidator::Check(const tag_frame_t& f, const ReceiveInfo& info) {
  if (!limits_.cameras.empty() && limits_.cameras.count(f.camera_id) == 0) return RejectReason::kUnknownCamera;
  const auto channel_camera = names_.CameraOfTagsChannel(info.channel);
  if (!channel_camera || *channel_camera != f.camera_id) return RejectReason::kChannelMismatch;
  if (f.width <= 0 || f.height <= 0 || f.width > limits_.max_image_side || f.height > limits_.max_image_side) {
    return RejectReason::kBadImageSize;
  }
  if (f.num_detections < 0 || f.num_detections > limits_.max_detections ||
      static_cast<std::size_t>(f.num_detections) != f.detections.size()) {
    return RejectReason::kTooManyItems;
  }
  if (f.seq < 0 || f.utime <= 0 || f.detect_time_us < 0) return RejectReason::kBadValue;
  const double tol = limits_.out_of_image_tolerance;
  const double xmax = f.width - 1 + tol, ymax = f.height - 1 + tol;
  auto inside = [&](double x, double y) { return x >= -tol && y >= -tol && x <= xmax && y <= ymax; };
  for (const auto& d : f.detections) {
    if (d.id < 0 || d.hamming < 0) return RejectReason::kBadValue;
    if (!std::isfinite(d.decision_margin) || !std::isfinite(d.center[0]) || !std::isfinite(d.center[1])) {
      return RejectReason::kNonFinite;
    }
    if (!inside(d.center[0], d.center[1])) return RejectReason::kOutOfImage;
    for (const auto& c : d.corners) {
      if (!std::isfinite(c[0]) || !std::isfinite(c[1])) return RejectReason::kNonFinite;
      if (!inside(c[0], c[1])) return RejectReason::kOutOfImage;
    }
  }
  const int64_t now = clock_ ? clock_() : 0;
  if (now > 0 && f.utime > now + limits_.future_tolerance_us) return RejectReason::kTimeFuture;
  auto it = newest_.find(f.camera_id);
  if (it != newest_.end() && f.utime < it->second - limits_.backwards_tolerance_us) return RejectReason::kTimeBackwards;
  newest_[f.camera_id] = std::max(it != newest_.end() ? it->second : f.utime, f.utime);
  newest_any_ = std::max(newest_any_, f.utime);
  return RejectReason::kNone;
}

}  // namespace rigrecon::bus
