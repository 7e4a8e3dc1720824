// File playback backends: `images` (folder or glob of PNG/JPEG) and `video` (any file OpenCV reads).
// Both pace at the recorded rate (Rate::kRealtime: frame i is due at start + (utime_i - utime_0) on the
// monotonic clock) or as fast as possible (Rate::kMax), optionally looping (utime keeps increasing across loops).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/videoio.hpp>

#include "capture/frame_source.h"

namespace rigrecon::capture {

// Paces a file source: maps recorded frame times to monotonic due times.
class PlaybackClock {
 public:
  explicit PlaybackClock(Rate rate) : rate_(rate) {}
  // Monotonic µs at which the frame recorded at `utime` is due (0 = now for Rate::kMax).
  int64_t DueMonotonic(int64_t utime);
  void Restart() { started_ = false; }

 private:
  Rate rate_;
  bool started_ = false;
  int64_t first_utime_ = 0;
  int64_t start_monotonic_ = 0;
};

// The image files a folder or glob names, sorted by path. Throws InputError when there are none.
std::vector<std::string> ListImageFiles(const std::string& folder_or_glob);
// One utime (µs) per line; blank lines and lines starting with '#' skipped. Throws InputError.
std::vector<int64_t> ReadTimestampsFile(const std::string& path);

class ImagesSource : public FrameSource {
 public:
  explicit ImagesSource(const SourceOptions& options);  // throws InputError
  std::string Backend() const override { return "images"; }
  std::string Description() const override { return options_.source; }
  int PollFd() const override { return -1; }
  int64_t NextReadMonotonic() const override;
  ReadResult Read(Frame* frame) override;
  std::size_t size() const { return files_.size(); }

 private:
  int64_t UtimeOf(int64_t global_index) const;

  SourceOptions options_;
  std::vector<std::string> files_;
  std::vector<int64_t> utimes_;   // recorded times (from the file) or empty (fps)
  int64_t base_utime_ = 0;        // fps mode: utime of frame 0
  int64_t period_us_ = 33333;     // fps period, or the mean recorded period (loop offsets)
  int64_t next_ = 0;              // global index of the next frame (across loops)
  bool ended_ = false;
  mutable PlaybackClock clock_;
  bool wall_paced_ = false;       // options_.shift_utime: pace on the system clock
  int64_t skipped_at_start_ = 0;  // frames already past when a wall-paced source started
  int64_t WallDueMonotonic(int64_t global_index) const;
  int64_t next_due_ = 0;
};

class VideoSource : public FrameSource {
 public:
  explicit VideoSource(const SourceOptions& options);  // throws InputError when the file cannot be opened
  std::string Backend() const override { return "video"; }
  std::string Description() const override { return options_.source; }
  int PollFd() const override { return -1; }
  int64_t NextReadMonotonic() const override;
  ReadResult Read(Frame* frame) override;

 private:
  bool Open(std::string* error);

  SourceOptions options_;
  cv::VideoCapture capture_;
  double fps_ = 30.0;
  int64_t expected_frames_ = 0;  // the container's frame count (0 = unknown)
  int64_t in_file_ = 0;          // frames read from the file in this pass
  int64_t next_ = 0;             // global frame index (across loops)
  int64_t base_utime_ = 0;
  bool ended_ = false;
  PlaybackClock clock_;
  int64_t next_due_ = 0;
  cv::Mat bgr_;
};

}  // namespace rigrecon::capture
