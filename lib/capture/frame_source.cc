#include "capture/frame_source.h"

#include <cmath>

#include "capture/file_sources.h"
#include "capture/image_decode.h"
#include "capture/v4l2_source.h"
#include "common/check.h"

namespace rigrecon::capture {

Rate ParseRate(const std::string& text) {
  if (text == "realtime") return Rate::kRealtime;
  if (text == "max") return Rate::kMax;
  throw InputError("unknown rate '" + text + "' (realtime, max)");
}

std::string RateName(Rate rate) { return rate == Rate::kMax ? "max" : "realtime"; }

void SourceOptions::Check() const {
  if (backend != "images" && backend != "video" && backend != "v4l2") {
    throw InputError("unknown backend '" + backend + "' (images, video, v4l2)");
  }
  if (source.empty()) throw InputError("no source given for backend " + backend + " (--source / --device)");
  if (!std::isfinite(fps) || fps < 0 || fps > 10000) throw InputError("fps must be in [0, 10000]");
  if (backend == "v4l2") {
    ParsePixelFormat(pixel_format);
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
      throw InputError("v4l2: width and height must be in 1..16384");
    }
    if (v4l2_buffers < 2 || v4l2_buffers > 32) throw InputError("v4l2: buffers must be in 2..32");
    if (!(reopen_backoff_min_s > 0) || !(reopen_backoff_max_s >= reopen_backoff_min_s)) {
      throw InputError("v4l2: reopen backoff must satisfy 0 < min <= max");
    }
  }
  if (!timestamps.empty() && backend != "images") {
    throw InputError("a timestamps file is only used by the images backend");
  }
}

std::unique_ptr<FrameSource> MakeFrameSource(const SourceOptions& options) {
  options.Check();
  if (options.backend == "images") return std::make_unique<ImagesSource>(options);
  if (options.backend == "video") return std::make_unique<VideoSource>(options);
  return std::make_unique<V4l2Source>(options);
}

}  // namespace rigrecon::capture
