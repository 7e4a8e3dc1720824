#include "bus/tag_frame_validator.h"

#include <algorithm>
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
  std::vector<int32_t> ids;
  ids.reserve(f.detections.size());
  for (const auto& d : f.detections) {
    if (d.id < 0 || d.hamming < 0) return RejectReason::kBadValue;
    ids.push_back(d.id);
    if (!std::isfinite(d.decision_margin) || !std::isfinite(d.center[0]) || !std::isfinite(d.center[1])) {
      return RejectReason::kNonFinite;
    }
    if (!inside(d.center[0], d.center[1])) return RejectReason::kOutOfImage;
    for (const auto& c : d.corners) {
      if (!std::isfinite(c[0]) || !std::isfinite(c[1])) return RejectReason::kNonFinite;
      if (!inside(c[0], c[1])) return RejectReason::kOutOfImage;
    }
  }
  // A detector reports each tag once; a second copy (forged or a duplicated datagram's merge) would count
  // twice in the estimate.
  std::sort(ids.begin(), ids.end());
  if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) return RejectReason::kDuplicateId;

  const int64_t now = clock_ ? clock_() : 0;
  if (now > 0 && f.utime > now + limits_.future_tolerance_us) return RejectReason::kTimeFuture;
  const int64_t offset = now > 0 ? f.utime - now : f.utime;
  auto it = newest_.find(f.camera_id);
  if (it != newest_.end()) {
    CameraTime& c = it->second;
    RejectReason verdict = RejectReason::kNone;
    if (f.utime < c.newest - limits_.backwards_tolerance_us) {
      verdict = RejectReason::kTimeBackwards;
    } else if (now > 0 && !c.offsets.empty() && f.utime > c.newest + limits_.jump_tolerance_us) {
      // Ahead of the camera's stream by more than the tolerance: an outlier only if its receive time does not
      // explain it (a camera that paused is ahead of its stream and of nothing else; frames delivered late
      // after a stall continue the stream).
      std::vector<int64_t> sorted = c.offsets;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
      if (offset > sorted[sorted.size() / 2] + limits_.jump_tolerance_us) verdict = RejectReason::kTimeJump;
    }
    if (verdict != RejectReason::kNone) {
      // Outliers that agree with each other (within the jump tolerance) and come in a row are a new stream.
      const bool agrees = c.candidate_count > 0 && offset >= c.candidate - limits_.jump_tolerance_us &&
                          offset <= c.candidate + limits_.jump_tolerance_us;
      c.candidate_count = agrees ? c.candidate_count + 1 : 1;
      c.candidate = offset;
      if (c.candidate_count < limits_.stream_switch_frames) return verdict;
      newest_.erase(it);  // the camera's clock really moved: start its history again from this frame
      it = newest_.end();
    } else {
      c.candidate_count = 0;
    }
  }
  if (it == newest_.end()) it = newest_.emplace(f.camera_id, CameraTime{f.utime, {}, 0, 0, 0}).first;
  CameraTime& c = it->second;
  c.newest = std::max(c.newest, f.utime);
  if (c.offsets.size() < kOffsets) {
    c.offsets.push_back(offset);
  } else {
    c.offsets[c.next] = offset;
    c.next = (c.next + 1) % kOffsets;
  }
  newest_any_ = std::max(newest_any_, f.utime);
  return RejectReason::kNone;
}

}  // namespace rigrecon::bus
