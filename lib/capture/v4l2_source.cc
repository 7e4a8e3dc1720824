#include "capture/v4l2_source.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/logging.h"
#include "common/time.h"

namespace rigrecon::capture {
namespace {

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

std::string FourCcString(uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((f >> (8 * i)) & 0xFF);
  return s;
}

}  // namespace

V4l2Source::V4l2Source(const SourceOptions& options)
    : options_(options), format_(ParsePixelFormat(options.pixel_format)) {
  // The device is opened by the first Read() (reopen_at_ = 0), so a missing device is reported through the
  // same path as a lost one.
}

V4l2Source::~V4l2Source() { Close(); }

int V4l2Source::Ioctl(unsigned long request, void* arg) {
  int rc;
  int tries = 0;
  do {
    rc = ::ioctl(fd_, request, arg);
  } while (rc == -1 && errno == EINTR && ++tries < 100);
  return rc;
}

bool V4l2Source::Open(std::string* error) {
  Close();
  fd_ = ::open(options_.source.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    *error = Errno(("open " + options_.source).c_str());
    return false;
  }
  auto fail = [&](const std::string& message) {
    *error = message;
    Close();
    return false;
  };
  v4l2_capability cap{};
  if (Ioctl(VIDIOC_QUERYCAP, &cap) < 0) return fail(Errno("VIDIOC_QUERYCAP (not a V4L2 device?)"));
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) return fail("device has no video capture capability");
  if (!(caps & V4L2_CAP_STREAMING)) return fail("device does not support streaming I/O");

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<uint32_t>(options_.width);
  fmt.fmt.pix.height = static_cast<uint32_t>(options_.height);
  fmt.fmt.pix.pixelformat = FourCc(format_);
  fmt.fmt.pix.field = V4L2_FIELD_ANY;
  if (Ioctl(VIDIOC_S_FMT, &fmt) < 0) return fail(Errno("VIDIOC_S_FMT"));
  if (fmt.fmt.pix.pixelformat != FourCc(format_)) {
    return fail("unsupported pixel format: asked for " + PixelFormatName(format_) + ", device offers " +
                FourCcString(fmt.fmt.pix.pixelformat));
  }
  width_ = static_cast<int>(fmt.fmt.pix.width);
  height_ = static_cast<int>(fmt.fmt.pix.height);
  bytesperline_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  auto log = GetLogger("capture");
  if (width_ != options_.width || height_ != options_.height) {
    log->warn("v4l2: {}: asked for {}x{}, device gives {}x{}", options_.source, options_.width, options_.height,
              width_, height_);
  }
  if (options_.fps > 0) {
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(options_.fps * 1000));
    if (Ioctl(VIDIOC_S_PARM, &parm) < 0) log->warn("v4l2: {}: cannot set {} fps: {}", options_.source,
                                                     options_.fps, std::strerror(errno));
  }
  v4l2_requestbuffers req{};
  req.count = static_cast<uint32_t>(options_.v4l2_buffers);
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (Ioctl(VIDIOC_REQBUFS, &req) < 0) return fail(Errno("VIDIOC_REQBUFS"));
  if (req.count < 2) return fail("device granted only " + std::to_string(req.count) + " buffer(s)");
  buffers_.assign(req.count, Buffer{});
  const auto mmap_buffer = [](uint32_t index) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = index;
    return buf;
  };
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf = mmap_buffer(i);
    if (Ioctl(VIDIOC_QUERYBUF, &buf) < 0) return fail(Errno("VIDIOC_QUERYBUF"));
    void* p = ::mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (p == MAP_FAILED) return fail(Errno("mmap"));
    buffers_[i] = {p, buf.length};
  }
  for (uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf = mmap_buffer(i);
    if (Ioctl(VIDIOC_QBUF, &buf) < 0) return fail(Errno("VIDIOC_QBUF"));
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Ioctl(VIDIOC_STREAMON, &type) < 0) return fail(Errno("VIDIOC_STREAMON"));
  streaming_ = true;
  have_sequence_ = false;
  log->info("v4l2: {} streaming {} {}x{} (bytesperline {}), {} buffers, driver {} card '{}'", options_.source,
            PixelFormatName(format_), width_, height_, bytesperline_, buffers_.size(),
            reinterpret_cast<const char*>(cap.driver), reinterpret_cast<const char*>(cap.card));
  if (ever_opened_) ++reopens_;
  ever_opened_ = true;
  return true;
}

void V4l2Source::Close() {
  if (fd_ >= 0 && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    Ioctl(VIDIOC_STREAMOFF, &type);  // may fail on a vanished device; nothing to do then
  }
  for (auto& b : buffers_) {
    if (b.start != nullptr) ::munmap(b.start, b.length);
  }
  buffers_.clear();
  if (fd_ >= 0) {
    // Release the driver's buffers (REQBUFS 0) so a reopen can allocate again; ignore failures.
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    Ioctl(VIDIOC_REQBUFS, &req);
    ::close(fd_);
  }
  fd_ = -1;
  streaming_ = false;
}

ReadResult V4l2Source::Lost(const std::string& error) {
  Close();
  backoff_s_ = options_.reopen_backoff_min_s;
  reopen_at_ = MonotonicUtime() + static_cast<int64_t>(backoff_s_ * 1e6);
  ReadResult r;
  r.status = ReadStatus::kDeviceLost;
  r.error = "v4l2: " + options_.source + ": " + error + "; reopening";
  return r;
}

ReadResult V4l2Source::Read(Frame* frame) {
  ReadResult result;
  if (!streaming_) {
    if (MonotonicUtime() < reopen_at_) return result;
    std::string error;
    if (Open(&error)) {
      if (reopens_ > 0) GetLogger("capture")->info("v4l2: {} reopened (reopen #{})", options_.source, reopens_);
      last_open_error_.clear();
      return result;
    }
    backoff_s_ = std::min(options_.reopen_backoff_max_s, std::max(options_.reopen_backoff_min_s, 2 * backoff_s_));
    reopen_at_ = MonotonicUtime() + static_cast<int64_t>(backoff_s_ * 1e6);
    // Report each distinct failure once (a missing device retried every 2 s would otherwise flood the log).
    if (error != last_open_error_) {
      last_open_error_ = error;
      result.error = "v4l2: " + options_.source + ": " + error + "; retrying every <= " +
                     std::to_string(options_.reopen_backoff_max_s) + " s";
    }
    return result;
  }
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  if (Ioctl(VIDIOC_DQBUF, &buf) < 0) {
    if (errno == EAGAIN || errno == EINTR) return result;  // no frame yet (or interrupted 100 times)
    return Lost(Errno("VIDIOC_DQBUF"));
  }
  const int64_t capture_utime = NowUtime();
  if (buf.index >= buffers_.size()) return Lost("driver returned buffer index " + std::to_string(buf.index));
  if (have_sequence_ && buf.sequence > last_sequence_ + 1) result.dropped = buf.sequence - last_sequence_ - 1;
  have_sequence_ = true;
  last_sequence_ = buf.sequence;

  std::string error;
  bool ok = false;
  if (buf.flags & V4L2_BUF_FLAG_ERROR) {
    error = "driver flagged the frame as corrupt";
  } else {
    ok = ConvertRawFrame(format_, static_cast<const uint8_t*>(buffers_[buf.index].start),
                         std::min<std::size_t>(buf.bytesused, buffers_[buf.index].length), width_, height_,
                         bytesperline_, &frame->gray, &error);
  }
  // Give the buffer back to the driver at once: the grey image is a copy.
  if (Ioctl(VIDIOC_QBUF, &buf) < 0) return Lost(Errno("VIDIOC_QBUF"));
  if (!ok) {
    result.status = ReadStatus::kBadFrame;
    result.error = "v4l2: " + options_.source + ": " + error;
    return result;
  }
  int64_t utime = capture_utime;
  if ((buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC &&
      (buf.timestamp.tv_sec != 0 || buf.timestamp.tv_usec != 0)) {
    const int64_t mono = static_cast<int64_t>(buf.timestamp.tv_sec) * 1000000 + buf.timestamp.tv_usec;
    const int64_t mapped = mono + (NowUtime() - MonotonicUtime());
    // A stamp from the future or more than 10 s old is not an exposure time: keep the dequeue time.
    if (mapped <= capture_utime + 1000 && mapped > capture_utime - 10000000) utime = mapped;
  }
  frame->utime = utime;
  frame->capture_utime = capture_utime;
  frame->source = options_.source;
  result.status = ReadStatus::kFrame;
  return result;
}

}  // namespace rigrecon::capture
