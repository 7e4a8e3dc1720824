// Semantic validation of tag_frame_t after a structurally safe decode (docs/architecture.md §5): known camera ids, channel
// and camera agree, sane image size, finite coordinates inside the image, bounded counts, and sane utime (not
// before the camera's previous accepted frame by more than a tolerance, not far ahead of the clock).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>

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
  std::map<std::string, int64_t> newest_;
  int64_t newest_any_ = 0;
};

}  // namespace rigrecon::bus
