// V4L2 capture backend: mmap streaming from a capture device (GREY, YUYV or MJPG, decoded to grey).
//  - Non-blocking fd, polled by the daemon's event loop; EAGAIN means "no frame yet", EINTR is retried.
//  - Driver timestamps: buffers flagged V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC are mapped to the system clock with
//    the current CLOCK_REALTIME - CLOCK_MONOTONIC offset; other clocks (or none) fall back to the dequeue time.
//  - Driver sequence gaps are reported as dropped frames.
//  - Loss (ENODEV, EIO, POLLERR, open failure, a format the device will not give): the source closes the
//    device, reports kDeviceLost once, then retries opening with exponential backoff (State() "reopening").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "capture/image_decode.h"

namespace rigrecon::capture {

class V4l2Source : public FrameSource {
 public:
  explicit V4l2Source(const SourceOptions& options);  // throws InputError for a bad pixel format name only
  ~V4l2Source() override;
  V4l2Source(const V4l2Source&) = delete;
  V4l2Source& operator=(const V4l2Source&) = delete;

  std::string Backend() const override { return "v4l2"; }
  std::string Description() const override { return options_.source; }
  int PollFd() const override { return streaming_ ? fd_ : -1; }
  int64_t NextReadMonotonic() const override { return streaming_ ? kNever : reopen_at_; }
  ReadResult Read(Frame* frame) override;
  std::string State() const override {
    if (streaming_) return "running";
    return ever_opened_ || !last_open_error_.empty() ? "reopening" : "starting";
  }
  int64_t Reopens() const override { return reopens_; }

  // Negotiated format (valid while streaming).
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  bool Open(std::string* error);  // open + negotiate + map + queue + stream on
  void Close();
  ReadResult Lost(const std::string& error);
  int Ioctl(unsigned long request, void* arg);  // retries EINTR

  SourceOptions options_;
  PixelFormat format_;
  int fd_ = -1;
  bool streaming_ = false;
  bool ever_opened_ = false;
  std::vector<Buffer> buffers_;
  int width_ = 0;
  int height_ = 0;
  int bytesperline_ = 0;
  bool have_sequence_ = false;
  uint32_t last_sequence_ = 0;
  int64_t reopen_at_ = 0;     // monotonic µs
  double backoff_s_ = 0.0;
  int64_t reopens_ = 0;
  std::string last_open_error_;
};

}  // namespace rigrecon::capture
