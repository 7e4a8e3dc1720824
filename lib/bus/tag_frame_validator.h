// Semantic validation of tag_frame_t after a structurally safe decode (docs/architecture.md §5): known camera ids, channel
// and camera agree, sane image size, finite coordinates inside the image, bounded counts, and sane utime (not
// before the camera's previous accepted frame by more than a tolerance, not far ahead of the clock), each tag
// id at most once per frame.
//
// Time outliers (SECURITY.md): one forged frame must not displace a camera's clock. A camera's frames have a
// steady offset utime - receive time (its clock offset plus its latency); a frame more than jump_tolerance_us
// ahead of both the camera's newest frame and the median of its recent accepted offsets is rejected (time_jump) and
// does not move the camera's newest utime, so the real frames behind it keep being accepted. A genuine clock
// step (or a forged frame that came first) is followed: after stream_switch_frames consecutive rejected frames
// that agree with each other, the camera's history restarts from them.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "bus/channels.h"
#include "bus/router.h"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::bus {

struct TagFrameLimits {
  std::set<std::string> cameras;        // accepted camera ids; empty = any
  int max_detections = 512;             // per frame
  int max_image_side = 16384;           // px
  double out_of_image_tolerance = 2.0;  // px a corner may lie outside [0, w-1] x [0, h-1] (sub-pixel refinement)
  int64_t backwards_tolerance_us = 0;   // a frame older than the camera's newest accepted one by more is rejected
  int64_t future_tolerance_us = 10'000'000;  // a frame newer than clock() by more is rejected
  int64_t jump_tolerance_us = 1'000'000;     // offset (utime - clock()) ahead of the camera's recent median
  int stream_switch_frames = 5;              // consecutive agreeing outliers that restart a camera's history
};

class TagFrameValidator {
 public:
  // `clock` gives "now" in µs (live: system clock; replay: the newest accepted utime, see ReplayClock).
  TagFrameValidator(TagFrameLimits limits, ChannelNames names, std::function<int64_t()> clock);

  // Checks and, when accepted, records the frame's utime as the camera's newest.
  RejectReason Check(const tag_frame_t& frame, const ReceiveInfo& info);
  Validator<tag_frame_t> AsValidator() {
    return [this](const tag_frame_t& f, const ReceiveInfo& i) { return Check(f, i); };
  }
  // Forget a camera's time history (e.g. after its daemon restarted with another clock).
  void ResetCamera(const std::string& camera_id) { newest_.erase(camera_id); }
  int64_t newest_utime() const { return newest_any_; }

 private:
  TagFrameLimits limits_;
  ChannelNames names_;
  std::function<int64_t()> clock_;
  struct CameraTime {
    int64_t newest = 0;                  // newest accepted utime
    std::vector<int64_t> offsets;        // recent accepted utime - clock() (ring of kOffsets)
    std::size_t next = 0;
    int64_t candidate = 0;               // offset (or utime, without a clock) of the pending outlier run
    int candidate_count = 0;
  };
  static constexpr std::size_t kOffsets = 15;
  std::map<std::string, CameraTime> newest_;
  int64_t newest_any_ = 0;
};

}  // namespace rigrecon::bus
