#include "capture/file_sources.h"

#include <glob.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "capture/image_decode.h"
#include "common/check.h"
#include "common/time.h"

namespace rigrecon::capture {
namespace {

bool HasImageExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

}  // namespace

int64_t PlaybackClock::DueMonotonic(int64_t utime) {
  if (rate_ == Rate::kMax) return 0;
  if (!started_) {
    started_ = true;
    first_utime_ = utime;
    start_monotonic_ = MonotonicUtime();
  }
  return start_monotonic_ + (utime - first_utime_);
}

std::vector<std::string> ListImageFiles(const std::string& folder_or_glob) {
  std::vector<std::string> files;
  std::error_code ec;
  if (std::filesystem::is_directory(folder_or_glob, ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(folder_or_glob, ec)) {
      // Every image-named entry is a frame slot, also a broken link: reading it fails and is reported then.
      std::error_code entry_ec;
      if (!entry.is_directory(entry_ec) && HasImageExtension(entry.path().string())) {
        files.push_back(entry.path().string());
      }
    }
    if (ec) throw InputError("images: cannot list folder " + folder_or_glob + ": " + ec.message());
  } else {
    glob_t g{};
    const int rc = ::glob(folder_or_glob.c_str(), 0, nullptr, &g);
    if (rc == 0) {
      for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    }
    globfree(&g);
    if (rc != 0 && rc != GLOB_NOMATCH) throw InputError("images: cannot expand glob " + folder_or_glob);
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw InputError("images: no PNG/JPEG files in '" + folder_or_glob + "' (a folder or a glob is expected)");
  }
  return files;
}

std::vector<int64_t> ReadTimestampsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open timestamps file " + path);
  std::vector<int64_t> utimes;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream is(line.substr(first));
    long long value = 0;
    std::string rest;
    if (!(is >> value) || (is >> rest && !rest.empty())) {
      throw InputError(path + ":" + std::to_string(line_number) + ": expected one integer utime (µs), got '" +
                       line + "'");
    }
    if (!utimes.empty() && value < utimes.back()) {
      throw InputError(path + ":" + std::to_string(line_number) + ": timestamps must not decrease");
    }
    utimes.push_back(value);
  }
  return utimes;
}

// ---------------------------------------------------------------------------------------------------------------
ImagesSource::ImagesSource(const SourceOptions& options) : options_(options), clock_(options.rate) {
  files_ = ListImageFiles(options_.source);
  if (!options_.timestamps.empty()) {
    utimes_ = ReadTimestampsFile(options_.timestamps);
    if (utimes_.size() != files_.size()) {
      throw InputError("images: " + options_.timestamps + " has " + std::to_string(utimes_.size()) +
                       " timestamps for " + std::to_string(files_.size()) + " images in " + options_.source);
    }
    if (utimes_.size() > 1) {
      period_us_ = std::max<int64_t>(1, (utimes_.back() - utimes_.front()) /
                                            static_cast<int64_t>(utimes_.size() - 1));
    }
    if (options_.shift_utime != 0 && options_.rate == Rate::kRealtime) {
      wall_paced_ = true;
      for (auto& u : utimes_) u += options_.shift_utime;
      const int64_t now = NowUtime();
      while (next_ < static_cast<int64_t>(utimes_.size()) && utimes_[static_cast<std::size_t>(next_)] < now - period_us_) {
        ++next_;
      }
      skipped_at_start_ = next_;
      next_due_ = WallDueMonotonic(next_);
    }
  } else {
    const double fps = options_.fps > 0 ? options_.fps : 30.0;
    period_us_ = std::max<int64_t>(1, static_cast<int64_t>(std::llround(1e6 / fps)));
    base_utime_ = NowUtime();
  }
  // The playback clock starts at the first Read() (next_due_ = 0: due at once).
}

int64_t ImagesSource::UtimeOf(int64_t global_index) const {
  const auto n = static_cast<int64_t>(files_.size());
  if (utimes_.empty()) {
    const double fps = options_.fps > 0 ? options_.fps : 30.0;
    return base_utime_ + static_cast<int64_t>(std::llround(static_cast<double>(global_index) * 1e6 / fps));
  }
  const int64_t pass = global_index / n;
  const int64_t loop_length = utimes_.back() - utimes_.front() + period_us_;
  return utimes_[static_cast<std::size_t>(global_index % n)] + pass * loop_length;
}

int64_t ImagesSource::WallDueMonotonic(int64_t global_index) const {
  // Monotonic time at which the system clock reads the frame's (shifted) utime.
  return MonotonicUtime() + (UtimeOf(global_index) - NowUtime());
}

int64_t ImagesSource::NextReadMonotonic() const { return ended_ ? kNever : next_due_; }

ReadResult ImagesSource::Read(Frame* frame) {
  ReadResult result;
  if (ended_) {
    result.status = ReadStatus::kEnd;
    return result;
  }
  const auto n = static_cast<int64_t>(files_.size());
  if (next_ >= n && !options_.loop) {
    ended_ = true;
    result.status = ReadStatus::kEnd;
    return result;
  }
  if (next_due_ > MonotonicUtime()) return result;  // early wake-up
  if (wall_paced_) {
    // Like a camera driver: a consumer that falls behind the recording loses the frames it is late for (counted
    // in seq as drops) instead of falling further behind; the newest frame already due is the one read.
    while (next_ + 1 < n && WallDueMonotonic(next_ + 1) <= MonotonicUtime()) {
      ++next_;
      ++result.dropped;
    }
  }
  const int64_t index = next_;
  const std::string& path = files_[static_cast<std::size_t>(index % n)];
  if (!wall_paced_) clock_.DueMonotonic(UtimeOf(index));  // starts the clock at the first frame
  ++next_;
  // After the last frame (no loop) the next Read() is due at once and reports the end.
  next_due_ = next_ >= n && !options_.loop ? 0 : wall_paced_ ? WallDueMonotonic(next_) : clock_.DueMonotonic(UtimeOf(next_));
  std::string error;
  if (!DecodeImageFile(path, &frame->gray, &error)) {
    result.status = ReadStatus::kBadFrame;
    result.error = error;
    return result;
  }
  frame->utime = UtimeOf(index);
  frame->capture_utime = NowUtime();
  frame->source = std::filesystem::path(path).filename().string();
  result.status = ReadStatus::kFrame;
  return result;
}

// ---------------------------------------------------------------------------------------------------------------
VideoSource::VideoSource(const SourceOptions& options) : options_(options), clock_(options.rate) {
  std::string error;
  if (!Open(&error)) throw InputError(error);
  const double file_fps = capture_.get(cv::CAP_PROP_FPS);
  fps_ = options_.fps > 0 ? options_.fps : (file_fps > 0.5 && file_fps < 1000 ? file_fps : 30.0);
  base_utime_ = NowUtime();
}

bool VideoSource::Open(std::string* error) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(options_.source, ec)) {
    *error = "video: no such file " + options_.source;
    return false;
  }
  capture_.release();
  if (!capture_.open(options_.source, cv::CAP_ANY) || !capture_.isOpened()) {
    *error = "video: OpenCV cannot open " + options_.source;
    return false;
  }
  const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  expected_frames_ = count > 0 && count < 1e9 ? static_cast<int64_t>(count) : 0;
  in_file_ = 0;
  return true;
}

int64_t VideoSource::NextReadMonotonic() const { return ended_ ? kNever : next_due_; }

ReadResult VideoSource::Read(Frame* frame) {
  ReadResult result;
  if (ended_) {
    result.status = ReadStatus::kEnd;
    return result;
  }
  if (next_due_ > MonotonicUtime()) return result;
  bool ok = false;
  try {
    ok = capture_.read(bgr_) && !bgr_.empty();
  } catch (const cv::Exception& e) {
    result.error = std::string("video: decode error: ") + e.what();
  }
  if (!ok) {
    std::string truncated;
    if (expected_frames_ > 0 && in_file_ < expected_frames_) {
      truncated = "video: " + options_.source + " ended after " + std::to_string(in_file_) + " of " +
                  std::to_string(expected_frames_) + " frames (truncated or corrupt)";
    }
    if (options_.loop && in_file_ > 0) {
      std::string error;
      if (Open(&error)) {
        result.status = ReadStatus::kNotReady;
        result.error = truncated;
        return result;
      }
      truncated = truncated.empty() ? error : truncated + "; " + error;
    }
    ended_ = true;
    result.status = ReadStatus::kEnd;
    if (result.error.empty()) result.error = truncated;
    return result;
  }
  const int64_t index = next_++;
  ++in_file_;
  clock_.DueMonotonic(base_utime_ + static_cast<int64_t>(std::llround(static_cast<double>(index) * 1e6 / fps_)));
  frame->utime = base_utime_ + static_cast<int64_t>(std::llround(static_cast<double>(index) * 1e6 / fps_));
  next_due_ = clock_.DueMonotonic(base_utime_ + static_cast<int64_t>(std::llround(
                                                    static_cast<double>(next_) * 1e6 / fps_)));
  if (bgr_.channels() == 1) {
    bgr_.copyTo(frame->gray);
  } else if (bgr_.channels() == 4) {
    cv::cvtColor(bgr_, frame->gray, cv::COLOR_BGRA2GRAY);
  } else {
    cv::cvtColor(bgr_, frame->gray, cv::COLOR_BGR2GRAY);
  }
  frame->capture_utime = NowUtime();
  frame->source = "video:" + std::to_string(index);
  result.status = ReadStatus::kFrame;
  return result;
}

}  // namespace rigrecon::capture
