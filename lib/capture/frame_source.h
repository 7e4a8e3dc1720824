// Where the capture daemon's images come from. One interface, three backends:
//   v4l2   : a V4L2 capture device, mmap streaming (GREY, YUYV, MJPG), driver timestamps, reopen after loss
//   video  : any file OpenCV's VideoCapture reads
//   images : a folder or glob of PNG/JPEG files in sorted order, timestamps from a file or a given fps
// Sources are driven by the daemon's single event loop (poll): each says which fd to poll (PollFd) and/or when
// it next wants Read() called (NextReadMonotonic); Read() never blocks for long.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

namespace rigrecon::capture {

// One image handed to the detector.
struct Frame {
  cv::Mat gray;                // CV_8UC1, owns its pixels
  int64_t utime = 0;           // µs, system clock: exposure time (driver timestamp, recorded or paced time)
  int64_t capture_utime = 0;   // µs, system clock: when the frame was in memory (start of the latency budget)
  std::string source;          // file name (images), "video:<n>" (video), device path (v4l2)
};

enum class ReadStatus {
  kFrame,       // *frame is filled
  kNotReady,    // nothing now (EAGAIN, early wake-up, device reopened); poll again. `error` may say why
  kBadFrame,    // one frame was lost (unreadable/corrupt file, driver error flag); `error` says why
  kDeviceLost,  // the device vanished or failed; the source retries with backoff (State() "reopening")
  kEnd,         // no more frames (file sources without loop)
};

struct ReadResult {
  ReadStatus status = ReadStatus::kNotReady;
  std::string error;      // human-readable; "" when none
  int64_t dropped = 0;    // frames lost before this one (driver sequence gaps); counted in seq
};

enum class Rate { kRealtime, kMax };

// Everything that selects and configures a source. Units: µs, frames/s, px.
struct SourceOptions {
  std::string backend = "images";  // "images", "video", "v4l2"
  std::string source;              // folder or glob (images), file (video), device path (v4l2)
  std::string timestamps;          // images: optional file with one utime (µs) per line, in file order
  double fps = 0.0;                // file backends without timestamps (0 = 30 for images, the file's rate for
                                   // video); v4l2: requested frame rate (0 = the driver's)
  Rate rate = Rate::kRealtime;     // file backends: recorded rate or as fast as possible
  bool loop = false;               // file backends: start again after the last frame
  // images with a timestamps file, realtime rate: add this to every recorded utime and pace on the system
  // clock, frame i due at wall time utimes[i] + shift_utime; frames already more than one period in the past
  // at start are skipped. Several daemons given the same shift replay one recording in step, and a restarted
  // daemon resumes where the recording is now instead of starting over (0 = off: recorded utimes, paced from
  // the daemon's start). Like a camera driver, a daemon that falls behind loses the frames it is late for
  // (counted as drops in seq) rather than publishing ever older frames.
  int64_t shift_utime = 0;
  int width = 640;                 // v4l2: requested size
  int height = 480;
  std::string pixel_format = "YUYV";  // v4l2: GREY | YUYV | MJPG (MJPEG accepted as a synonym)
  int v4l2_buffers = 4;            // v4l2: mmap buffers requested
  double reopen_backoff_min_s = 0.1;  // v4l2: first retry delay after a loss; doubles up to the max
  double reopen_backoff_max_s = 2.0;

  void Check() const;  // throws InputError
};

Rate ParseRate(const std::string& text);  // "realtime" | "max"; throws InputError
std::string RateName(Rate rate);

class FrameSource {
 public:
  static constexpr int64_t kNever = std::numeric_limits<int64_t>::max();
  virtual ~FrameSource() = default;

  virtual std::string Backend() const = 0;
  virtual std::string Description() const = 0;  // device path, file, folder/glob
  // fd the event loop polls for POLLIN (-1: none now). POLLERR/POLLHUP also mean "call Read()".
  virtual int PollFd() const = 0;
  // Monotonic µs at which Read() should be called even without fd activity (kNever: only on fd activity).
  virtual int64_t NextReadMonotonic() const = 0;
  virtual ReadResult Read(Frame* frame) = 0;
  // "running" or "reopening" (device lost, retrying).
  virtual std::string State() const { return "running"; }
  virtual int64_t Reopens() const { return 0; }
};

// Makes the backend named by options.backend. Throws InputError for bad configuration (unknown backend, empty
// folder, unreadable timestamps file, unsupported pixel format name); a missing device is not an error here
// (the v4l2 source retries).
std::unique_ptr<FrameSource> MakeFrameSource(const SourceOptions& options);

}  // namespace rigrecon::capture
