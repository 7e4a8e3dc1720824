// A user-space fake V4L2 capture device for tests, loaded with LD_PRELOAD into the unmodified daemon binary.
// It interposes open/open64/openat/openat64/__open_2/__open64_2, ioctl, mmap/mmap64, munmap, poll, select,
// read and close for one fake device path and passes every other call through to libc.
//
// Model of the driver (vb2-like): after STREAMON, frame slot i becomes ready at t0 + i / fps (CLOCK_MONOTONIC).
// A ready slot fills the oldest queued buffer (sequence = i, timestamp = ready time, flags
// TIMESTAMP_MONOTONIC); with no queued buffer the slot is dropped (a sequence gap). Frame content cycles over
// the files of FAKE_V4L2_FRAMES with the extension of the negotiated format (.grey, .yuyv, .mjpg).
//
// Environment (read at the first intercepted call):
//   FAKE_V4L2_DEVICE       device path (default /dev/video0)
//   FAKE_V4L2_FRAMES       folder with the frame files (required)
//   FAKE_V4L2_WIDTH/HEIGHT the only size the device offers (default 640x480)
//   FAKE_V4L2_FORMATS      formats offered, comma-separated fourccs (default GREY,YUYV,MJPG)
//   FAKE_V4L2_FPS          frame rate (default 30; VIDIOC_S_PARM changes it)
//   FAKE_V4L2_EAGAIN_EVERY k: every k-th VIDIOC_DQBUF fails with EAGAIN although a frame is ready
//   FAKE_V4L2_EINTR_EVERY  k: every k-th VIDIOC_DQBUF and every k-th poll fails with EINTR
//   FAKE_V4L2_CORRUPT_EVERY k: every k-th frame carries V4L2_BUF_FLAG_ERROR
//   FAKE_V4L2_VANISH_AFTER n: after n dequeued frames the device vanishes (ioctl/mmap/read: ENODEV, poll:
//                          POLLERR|POLLHUP, open: ENOENT) for FAKE_V4L2_VANISH_MS ms (default 500), then it can
//                          be opened again (a new stream, sequence from 0)
//   FAKE_V4L2_ABSENT_MS    the device does not exist for the first ms after the first call
//   FAKE_V4L2_LOG          file that gets one line per event (open, S_FMT, REQBUFS, STREAMON, VANISH, VIOLATION,
//                          close with counters)
#include <dlfcn.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/select.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <dirent.h>
#include <mutex>
#include <string>
#include <vector>

namespace {

using OpenFn = int (*)(const char*, int, ...);
using OpenatFn = int (*)(int, const char*, int, ...);
using Open2Fn = int (*)(const char*, int);
using IoctlFn = int (*)(int, unsigned long, ...);
using MmapFn = void* (*)(void*, size_t, int, int, int, off_t);
using MunmapFn = int (*)(void*, size_t);
using PollFn = int (*)(struct pollfd*, nfds_t, int);
using SelectFn = int (*)(int, fd_set*, fd_set*, fd_set*, struct timeval*);
using CloseFn = int (*)(int);
using ReadFn = ssize_t (*)(int, void*, size_t);

struct Real {
  OpenFn open = nullptr, open64 = nullptr;
  OpenatFn openat = nullptr, openat64 = nullptr;
  Open2Fn open_2 = nullptr, open64_2 = nullptr;
  IoctlFn ioctl = nullptr;
  MmapFn mmap = nullptr, mmap64 = nullptr;
  MunmapFn munmap = nullptr;
  PollFn poll = nullptr;
  SelectFn select = nullptr;
  CloseFn close = nullptr;
  ReadFn read = nullptr;
};
Real real;

int64_t NowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

struct Buffer {
  void* mem = nullptr;
  size_t length = 0;
  enum State { kDequeued, kQueued, kDone } state = kDequeued;
  uint32_t bytesused = 0;
  uint32_t sequence = 0;
  uint32_t flags = 0;
  int64_t timestamp_us = 0;
};

struct Config {
  std::string device = "/dev/video0";
  std::string frames_dir;
  int width = 640, height = 480;
  std::vector<uint32_t> formats;
  double fps = 30;
  int eagain_every = 0, eintr_every = 0, corrupt_every = 0, vanish_after = 0, vanish_ms = 500, absent_ms = 0;
  std::string log_path;
};

struct Session {
  int fd = -1;
  bool dead = false;  // the device vanished under this open file
  uint32_t pixelformat = 0;
  bool streaming = false;
  int64_t t0 = 0;
  int64_t next_slot = 0;  // next frame slot to become ready
  std::vector<Buffer> buffers;
  std::deque<int> queued;  // FIFO of queued buffer indices
  std::deque<int> done;
  int64_t dqbuf_calls = 0;
};

struct State {
  std::mutex mu;
  bool initialised = false;
  Config cfg;
  std::vector<Session> sessions;
  int64_t first_call_us = 0;
  int64_t vanished_until_us = 0;
  bool vanish_done = false;
  int64_t frames_global = 0;     // slots ready since the first stream (content index)
  int64_t delivered = 0;         // frames dequeued by the application
  int64_t dropped = 0;           // slots with no queued buffer
  int64_t eagain = 0, eintr = 0, violations = 0, poll_calls = 0;
  std::vector<std::vector<uint8_t>> frame_cache[3];  // per format kind
  std::FILE* log = nullptr;
};
State& S() {
  static State* s = new State;  // never destroyed: calls may come during exit
  return *s;
}

void Log(const char* fmt, ...) {
  State& s = S();
  if (s.cfg.log_path.empty()) return;
  if (s.log == nullptr) s.log = std::fopen(s.cfg.log_path.c_str(), "a");
  if (s.log == nullptr) return;
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(s.log, fmt, ap);
  va_end(ap);
  std::fputc('\n', s.log);
  std::fflush(s.log);
}

uint32_t ParseFourCc(const std::string& t) {
  if (t.size() != 4) return 0;
  return v4l2_fourcc(t[0], t[1], t[2], t[3]);
}

std::string FourCcName(uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[static_cast<size_t>(i)] = static_cast<char>((f >> (8 * i)) & 0xFF);
  return s;
}

int KindOf(uint32_t f) { return f == V4L2_PIX_FMT_GREY ? 0 : f == V4L2_PIX_FMT_YUYV ? 1 : 2; }
const char* ExtOf(uint32_t f) { return f == V4L2_PIX_FMT_GREY ? ".grey" : f == V4L2_PIX_FMT_YUYV ? ".yuyv" : ".mjpg"; }

void Init() {
  State& s = S();
  if (s.initialised) return;
  s.initialised = true;
  real.open = reinterpret_cast<OpenFn>(dlsym(RTLD_NEXT, "open"));
  real.open64 = reinterpret_cast<OpenFn>(dlsym(RTLD_NEXT, "open64"));
  real.openat = reinterpret_cast<OpenatFn>(dlsym(RTLD_NEXT, "openat"));
  real.openat64 = reinterpret_cast<OpenatFn>(dlsym(RTLD_NEXT, "openat64"));
  real.open_2 = reinterpret_cast<Open2Fn>(dlsym(RTLD_NEXT, "__open_2"));
  real.open64_2 = reinterpret_cast<Open2Fn>(dlsym(RTLD_NEXT, "__open64_2"));
  real.ioctl = reinterpret_cast<IoctlFn>(dlsym(RTLD_NEXT, "ioctl"));
  real.mmap = reinterpret_cast<MmapFn>(dlsym(RTLD_NEXT, "mmap"));
  real.mmap64 = reinterpret_cast<MmapFn>(dlsym(RTLD_NEXT, "mmap64"));
  real.munmap = reinterpret_cast<MunmapFn>(dlsym(RTLD_NEXT, "munmap"));
  real.poll = reinterpret_cast<PollFn>(dlsym(RTLD_NEXT, "poll"));
  real.select = reinterpret_cast<SelectFn>(dlsym(RTLD_NEXT, "select"));
  real.close = reinterpret_cast<CloseFn>(dlsym(RTLD_NEXT, "close"));
  real.read = reinterpret_cast<ReadFn>(dlsym(RTLD_NEXT, "read"));
  Config& c = s.cfg;
  if (const char* v = std::getenv("FAKE_V4L2_DEVICE")) c.device = v;
  if (const char* v = std::getenv("FAKE_V4L2_FRAMES")) c.frames_dir = v;
  if (const char* v = std::getenv("FAKE_V4L2_LOG")) c.log_path = v;
  c.width = EnvInt("FAKE_V4L2_WIDTH", 640);
  c.height = EnvInt("FAKE_V4L2_HEIGHT", 480);
  if (const char* v = std::getenv("FAKE_V4L2_FPS")) c.fps = std::atof(v);
  if (c.fps <= 0) c.fps = 30;
  std::string formats = std::getenv("FAKE_V4L2_FORMATS") ? std::getenv("FAKE_V4L2_FORMATS") : "GREY,YUYV,MJPG";
  size_t start = 0;
  while (start <= formats.size()) {
    size_t comma = formats.find(',', start);
    if (comma == std::string::npos) comma = formats.size();
    const uint32_t f = ParseFourCc(formats.substr(start, comma - start));
    if (f != 0) c.formats.push_back(f);
    start = comma + 1;
  }
  c.eagain_every = EnvInt("FAKE_V4L2_EAGAIN_EVERY", 0);
  c.eintr_every = EnvInt("FAKE_V4L2_EINTR_EVERY", 0);
  c.corrupt_every = EnvInt("FAKE_V4L2_CORRUPT_EVERY", 0);
  c.vanish_after = EnvInt("FAKE_V4L2_VANISH_AFTER", 0);
  c.vanish_ms = EnvInt("FAKE_V4L2_VANISH_MS", 500);
  c.absent_ms = EnvInt("FAKE_V4L2_ABSENT_MS", 0);
  s.first_call_us = NowUs();
}

// Frame files of one format, loaded once (sorted by name).
const std::vector<std::vector<uint8_t>>& Frames(uint32_t format) {
  State& s = S();
  auto& cache = s.frame_cache[KindOf(format)];
  if (!cache.empty() || s.cfg.frames_dir.empty()) return cache;
  std::vector<std::string> names;
  if (DIR* d = opendir(s.cfg.frames_dir.c_str())) {
    const std::string ext = ExtOf(format);
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > ext.size() && n.compare(n.size() - ext.size(), ext.size(), ext) == 0) names.push_back(n);
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  for (const auto& n : names) {
    std::FILE* f = std::fopen((s.cfg.frames_dir + "/" + n).c_str(), "rb");
    if (f == nullptr) continue;
    std::vector<uint8_t> bytes;
    uint8_t chunk[65536];
    size_t got;
    while ((got = std::fread(chunk, 1, sizeof chunk, f)) > 0) bytes.insert(bytes.end(), chunk, chunk + got);
    std::fclose(f);
    cache.push_back(std::move(bytes));
  }
  Log("FRAMES %s %zu", FourCcName(format).c_str(), cache.size());
  return cache;
}

Session* Find(int fd) {
  if (fd < 0) return nullptr;
  for (auto& sess : S().sessions) {
    if (sess.fd == fd) return &sess;
  }
  return nullptr;
}

bool DeviceAbsent() {
  State& s = S();
  const int64_t now = NowUs();
  if (s.cfg.absent_ms > 0 && now < s.first_call_us + int64_t{s.cfg.absent_ms} * 1000) return true;
  return now < s.vanished_until_us;
}

uint32_t BytesPerLine(uint32_t f) {
  const auto w = static_cast<uint32_t>(S().cfg.width);
  return f == V4L2_PIX_FMT_GREY ? w : f == V4L2_PIX_FMT_YUYV ? 2 * w : 0;
}

uint32_t SizeImage(uint32_t f) {
  const auto w = static_cast<uint32_t>(S().cfg.width), h = static_cast<uint32_t>(S().cfg.height);
  if (f == V4L2_PIX_FMT_GREY) return w * h;
  if (f == V4L2_PIX_FMT_YUYV) return 2 * w * h;
  size_t largest = 0;
  for (const auto& fr : Frames(f)) largest = std::max(largest, fr.size());
  return static_cast<uint32_t>(std::max<size_t>(largest, size_t{w} * h));
}

int64_t PeriodUs() { return static_cast<int64_t>(1e6 / S().cfg.fps); }

void Vanish() {
  State& s = S();
  s.vanish_done = true;
  s.vanished_until_us = NowUs() + int64_t{s.cfg.vanish_ms} * 1000;
  for (auto& sess : s.sessions) {
    sess.dead = true;
    sess.streaming = false;
  }
  Log("VANISH for %d ms after %lld delivered", s.cfg.vanish_ms, static_cast<long long>(s.delivered));
}

// Advances the driver model of one session to now.
void Advance(Session& sess) {
  if (!sess.streaming || sess.dead) return;
  State& s = S();
  const int64_t now = NowUs();
  const int64_t period = PeriodUs();
  const auto& frames = Frames(sess.pixelformat);
  while (sess.t0 + sess.next_slot * period <= now) {
    const int64_t slot = sess.next_slot++;
    const int64_t content = s.frames_global++;
    if (sess.queued.empty()) {
      ++s.dropped;
      continue;
    }
    const int index = sess.queued.front();
    sess.queued.pop_front();
    Buffer& b = sess.buffers[static_cast<size_t>(index)];
    b.bytesused = 0;
    if (!frames.empty()) {
      const auto& data = frames[static_cast<size_t>(content % static_cast<int64_t>(frames.size()))];
      const size_t n = std::min(data.size(), b.length);
      std::memcpy(b.mem, data.data(), n);
      b.bytesused = static_cast<uint32_t>(n);
    }
    b.sequence = static_cast<uint32_t>(slot);
    b.timestamp_us = sess.t0 + slot * period;
    b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF | V4L2_BUF_FLAG_DONE;
    if (s.cfg.corrupt_every > 0 && (content + 1) % s.cfg.corrupt_every == 0) b.flags |= V4L2_BUF_FLAG_ERROR;
    b.state = Buffer::kDone;
    sess.done.push_back(index);
  }
}

int64_t NextReadyUs(const Session& sess) {
  if (!sess.streaming || sess.dead) return INT64_MAX;
  return sess.t0 + sess.next_slot * PeriodUs();
}

void FreeBuffers(Session& sess) {
  for (auto& b : sess.buffers) {
    if (b.mem != nullptr) real.munmap(b.mem, b.length);
  }
  sess.buffers.clear();
  sess.queued.clear();
  sess.done.clear();
}

int Fail(int err) {
  errno = err;
  return -1;
}

void FillFormat(v4l2_format* f, uint32_t pixelformat) {
  f->fmt.pix.width = static_cast<uint32_t>(S().cfg.width);
  f->fmt.pix.height = static_cast<uint32_t>(S().cfg.height);
  f->fmt.pix.pixelformat = pixelformat;
  f->fmt.pix.field = V4L2_FIELD_NONE;
  f->fmt.pix.bytesperline = BytesPerLine(pixelformat);
  f->fmt.pix.sizeimage = SizeImage(pixelformat);
  f->fmt.pix.colorspace = V4L2_COLORSPACE_SRGB;
}

int FakeIoctl(Session& sess, unsigned long request, void* arg) {
  State& s = S();
  if (sess.dead) return Fail(ENODEV);
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(arg);
      std::memset(cap, 0, sizeof *cap);
      std::snprintf(reinterpret_cast<char*>(cap->driver), sizeof cap->driver, "fake_v4l2");
      std::snprintf(reinterpret_cast<char*>(cap->card), sizeof cap->card, "rigrecon fake camera");
      std::snprintf(reinterpret_cast<char*>(cap->bus_info), sizeof cap->bus_info, "platform:fake");
      cap->version = 0x00060100;
      cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_READWRITE;
      cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* f = static_cast<v4l2_fmtdesc*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || f->index >= s.cfg.formats.size()) return Fail(EINVAL);
      f->pixelformat = s.cfg.formats[f->index];
      f->flags = f->pixelformat == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
      std::snprintf(reinterpret_cast<char*>(f->description), sizeof f->description, "%s",
                    FourCcName(f->pixelformat).c_str());
      return 0;
    }
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT: {
      auto* f = static_cast<v4l2_format*>(arg);
      if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
      if (request == VIDIOC_G_FMT) {
        FillFormat(f, sess.pixelformat);
        return 0;
      }
      if (request == VIDIOC_S_FMT && !sess.buffers.empty()) return Fail(EBUSY);
      const uint32_t asked = f->fmt.pix.pixelformat;
      const uint32_t asked_w = f->fmt.pix.width, asked_h = f->fmt.pix.height;
      const bool offered = std::find(s.cfg.formats.begin(), s.cfg.formats.end(), asked) != s.cfg.formats.end();
      const uint32_t chosen = offered ? asked : s.cfg.formats.front();  // like real drivers: adjust, not fail
      FillFormat(f, chosen);
      if (request == VIDIOC_S_FMT) {
        sess.pixelformat = chosen;
        Log("S_FMT asked %s %ux%u got %s %dx%d", FourCcName(asked).c_str(), asked_w, asked_h,
            FourCcName(chosen).c_str(), s.cfg.width, s.cfg.height);
      }
      return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(arg);
      if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
      if (request == VIDIOC_S_PARM && p->parm.capture.timeperframe.numerator > 0 &&
          p->parm.capture.timeperframe.denominator > 0) {
        s.cfg.fps = static_cast<double>(p->parm.capture.timeperframe.denominator) /
                    p->parm.capture.timeperframe.numerator;
        Log("S_PARM fps %.3f", s.cfg.fps);
      }
      p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
      p->parm.capture.timeperframe.numerator = 1000;
      p->parm.capture.timeperframe.denominator = static_cast<uint32_t>(s.cfg.fps * 1000);
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(arg);
      if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP) return Fail(EINVAL);
      if (sess.streaming) return Fail(EBUSY);
      FreeBuffers(sess);
      if (r->count == 0) return 0;
      if (sess.pixelformat == 0) sess.pixelformat = s.cfg.formats.front();
      r->count = std::clamp<uint32_t>(r->count, 2, 8);
      const size_t page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
      const size_t length = (SizeImage(sess.pixelformat) + page - 1) / page * page;
      for (uint32_t i = 0; i < r->count; ++i) {
        Buffer b;
        b.length = length;
        b.mem = real.mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
        if (b.mem == MAP_FAILED) return Fail(ENOMEM);
        sess.buffers.push_back(b);
      }
      Log("REQBUFS %u length %zu", r->count, length);
      return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF:
    case VIDIOC_DQBUF: {
      auto* b = static_cast<v4l2_buffer*>(arg);
      if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return Fail(EINVAL);
      if (request == VIDIOC_DQBUF) {
        if (!sess.streaming) return Fail(EINVAL);
        ++sess.dqbuf_calls;
        if (s.cfg.eintr_every > 0 && sess.dqbuf_calls % s.cfg.eintr_every == 0) {
          ++s.eintr;
          return Fail(EINTR);
        }
        Advance(sess);
        if (s.cfg.eagain_every > 0 && sess.dqbuf_calls % s.cfg.eagain_every == 0) {
          ++s.eagain;
          return Fail(EAGAIN);
        }
        if (sess.done.empty()) {
          ++s.eagain;
          return Fail(EAGAIN);  // the daemon opens non-blocking
        }
        const int index = sess.done.front();
        sess.done.pop_front();
        Buffer& buf = sess.buffers[static_cast<size_t>(index)];
        buf.state = Buffer::kDequeued;
        std::memset(b, 0, sizeof *b);
        b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b->memory = V4L2_MEMORY_MMAP;
        b->index = static_cast<uint32_t>(index);
        b->bytesused = buf.bytesused;
        b->flags = buf.flags & ~static_cast<uint32_t>(V4L2_BUF_FLAG_DONE);
        b->field = V4L2_FIELD_NONE;
        b->sequence = buf.sequence;
        b->timestamp.tv_sec = buf.timestamp_us / 1000000;
        b->timestamp.tv_usec = buf.timestamp_us % 1000000;
        b->length = static_cast<uint32_t>(buf.length);
        b->m.offset = static_cast<uint32_t>(index) * static_cast<uint32_t>(buf.length);
        ++s.delivered;
        if (s.cfg.vanish_after > 0 && !s.vanish_done && s.delivered >= s.cfg.vanish_after) {
          Vanish();  // this frame still arrives; the next call sees ENODEV
        }
        return 0;
      }
      if (b->index >= sess.buffers.size()) return Fail(EINVAL);
      Buffer& buf = sess.buffers[b->index];
      if (request == VIDIOC_QUERYBUF) {
        b->length = static_cast<uint32_t>(buf.length);
        b->m.offset = b->index * static_cast<uint32_t>(buf.length);
        b->flags = buf.state == Buffer::kQueued ? V4L2_BUF_FLAG_QUEUED : 0;
        return 0;
      }
      if (buf.state != Buffer::kDequeued) {
        ++s.violations;
        Log("VIOLATION QBUF of buffer %u that is not dequeued", b->index);
        return Fail(EINVAL);
      }
      buf.state = Buffer::kQueued;
      sess.queued.push_back(static_cast<int>(b->index));
      b->flags |= V4L2_BUF_FLAG_QUEUED;
      return 0;
    }
    case VIDIOC_STREAMON:
    case VIDIOC_STREAMOFF: {
      if (*static_cast<int*>(arg) != V4L2_BUF_TYPE_VIDEO_CAPTURE) return Fail(EINVAL);
      if (request == VIDIOC_STREAMON) {
        if (sess.buffers.empty()) return Fail(EINVAL);
        if (!sess.streaming) {
          sess.streaming = true;
          sess.t0 = NowUs() + PeriodUs();
          sess.next_slot = 0;
          Log("STREAMON %s buffers %zu", FourCcName(sess.pixelformat).c_str(), sess.buffers.size());
        }
      } else {
        sess.streaming = false;
        sess.queued.clear();
        sess.done.clear();
        for (auto& buf : sess.buffers) buf.state = Buffer::kDequeued;
        Log("STREAMOFF");
      }
      return 0;
    }
    default:
      return Fail(ENOTTY);
  }
}

int OpenFake(const char* path) {
  State& s = S();
  if (DeviceAbsent()) {
    Log("OPEN %s refused: device absent", path);
    return Fail(ENOENT);
  }
  const int fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (fd < 0) return -1;
  Session sess;
  sess.fd = fd;
  s.sessions.push_back(sess);
  Log("OPEN %s fd %d", path, fd);
  return fd;
}

bool IsDevice(const char* path) { return path != nullptr && S().cfg.device == path; }

// Poll with fake fds: the fake entries are hidden from the real poll (negative fd) and their readiness computed
// from the driver model; the real poll's timeout is cut at the next frame time.
int FakePoll(struct pollfd* fds, nfds_t nfds, int timeout) {
  State& s = S();
  std::unique_lock<std::mutex> lock(s.mu);
  std::vector<int> fake;
  for (nfds_t i = 0; i < nfds; ++i) {
    if (Find(fds[i].fd) != nullptr) fake.push_back(static_cast<int>(i));
  }
  if (fake.empty()) {
    lock.unlock();
    return real.poll(fds, nfds, timeout);
  }
  ++s.poll_calls;
  if (s.cfg.eintr_every > 0 && s.poll_calls % s.cfg.eintr_every == 0) {
    ++s.eintr;
    return Fail(EINTR);
  }
  const int64_t deadline = timeout < 0 ? INT64_MAX : NowUs() + int64_t{timeout} * 1000;
  std::vector<int> saved(fake.size());
  for (;;) {
    int ready = 0;
    int64_t next = deadline;
    for (size_t k = 0; k < fake.size(); ++k) {
      pollfd& p = fds[fake[k]];
      Session* sess = Find(p.fd);
      Advance(*sess);
      short rev = 0;
      if (sess->dead) rev = POLLERR | POLLHUP;
      else if (!sess->done.empty()) rev = static_cast<short>(p.events & (POLLIN | POLLRDNORM));
      else if (!sess->streaming) rev = POLLERR;  // as vb2: polling a non-streaming queue is an error
      p.revents = rev;
      if (rev != 0) ++ready;
      next = std::min(next, NextReadyUs(*sess));
      saved[k] = p.fd;
      p.fd = ~p.fd;  // hidden from the real poll
    }
    const int64_t now = NowUs();
    const int wait_ms = ready > 0 ? 0 : static_cast<int>(std::clamp<int64_t>((next - now + 999) / 1000, 0, INT32_MAX));
    lock.unlock();
    const int rc = real.poll(fds, nfds, wait_ms);
    const int err = errno;
    lock.lock();
    for (size_t k = 0; k < fake.size(); ++k) fds[fake[k]].fd = saved[k];
    if (rc < 0) {
      errno = err;
      return rc;
    }
    if (ready > 0) {
      for (size_t k = 0; k < fake.size(); ++k) {
        // the real poll cleared the hidden entries' revents; recompute
        Session* sess = Find(fds[fake[k]].fd);
        short rev = 0;
        if (sess->dead) rev = POLLERR | POLLHUP;
        else if (!sess->done.empty()) rev = static_cast<short>(fds[fake[k]].events & (POLLIN | POLLRDNORM));
        else if (!sess->streaming) rev = POLLERR;
        fds[fake[k]].revents = rev;
      }
      return rc + ready;
    }
    if (rc > 0 || NowUs() >= deadline) return rc;
  }
}

}  // namespace

extern "C" {

#define RIGRECON_FAKE_OPEN_BODY(real_call)                               \
  Init();                                                                \
  if (IsDevice(path)) {                                                  \
    std::lock_guard<std::mutex> lock(S().mu);                            \
    return OpenFake(path);                                               \
  }                                                                      \
  return real_call;

int open(const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  RIGRECON_FAKE_OPEN_BODY(real.open(path, flags, mode))
}
int open64(const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  RIGRECON_FAKE_OPEN_BODY(real.open64(path, flags, mode))
}
int openat(int dirfd, const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  RIGRECON_FAKE_OPEN_BODY(real.openat(dirfd, path, flags, mode))
}
int openat64(int dirfd, const char* path, int flags, ...) {
  mode_t mode = 0;
  if (flags & (O_CREAT | O_TMPFILE)) {
    va_list ap;
    va_start(ap, flags);
    mode = va_arg(ap, mode_t);
    va_end(ap);
  }
  RIGRECON_FAKE_OPEN_BODY(real.openat64(dirfd, path, flags, mode))
}
int __open_2(const char* path, int flags) { RIGRECON_FAKE_OPEN_BODY(real.open_2(path, flags)) }
int __open64_2(const char* path, int flags) { RIGRECON_FAKE_OPEN_BODY(real.open64_2(path, flags)) }

int ioctl(int fd, unsigned long request, ...) {
  Init();
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  {
    std::lock_guard<std::mutex> lock(S().mu);
    if (Session* sess = Find(fd)) return FakeIoctl(*sess, request, arg);
  }
  return real.ioctl(fd, request, arg);
}

static void* FakeMmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset, MmapFn fn) {
  Init();
  {
    std::lock_guard<std::mutex> lock(S().mu);
    if (Session* sess = Find(fd)) {
      if (sess->dead) {
        errno = ENODEV;
        return MAP_FAILED;
      }
      for (size_t i = 0; i < sess->buffers.size(); ++i) {
        const Buffer& b = sess->buffers[i];
        if (static_cast<off_t>(i * b.length) == offset && length <= b.length) return b.mem;
      }
      errno = EINVAL;
      return MAP_FAILED;
    }
  }
  return fn(addr, length, prot, flags, fd, offset);
}
void* mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset) {
  Init();
  return FakeMmap(addr, length, prot, flags, fd, offset, real.mmap);
}
void* mmap64(void* addr, size_t length, int prot, int flags, int fd, off_t offset) {
  Init();
  return FakeMmap(addr, length, prot, flags, fd, offset, real.mmap64);
}

int munmap(void* addr, size_t length) {
  Init();
  {
    std::lock_guard<std::mutex> lock(S().mu);
    for (auto& sess : S().sessions) {
      for (auto& b : sess.buffers) {
        if (b.mem == addr) return 0;  // the fake keeps its buffers until REQBUFS 0 or close
      }
    }
  }
  return real.munmap(addr, length);
}

int poll(struct pollfd* fds, nfds_t nfds, int timeout) {
  Init();
  return FakePoll(fds, nfds, timeout);
}

int select(int nfds, fd_set* readfds, fd_set* writefds, fd_set* exceptfds, struct timeval* timeout) {
  Init();
  bool any_fake = false;
  {
    std::lock_guard<std::mutex> lock(S().mu);
    for (const auto& sess : S().sessions) {
      if (sess.fd < nfds && ((readfds && FD_ISSET(sess.fd, readfds)) || (exceptfds && FD_ISSET(sess.fd, exceptfds)))) {
        any_fake = true;
      }
    }
  }
  if (!any_fake) return real.select(nfds, readfds, writefds, exceptfds, timeout);
  std::vector<pollfd> p;
  for (int fd = 0; fd < nfds; ++fd) {
    short ev = 0;
    if (readfds && FD_ISSET(fd, readfds)) ev |= POLLIN;
    if (writefds && FD_ISSET(fd, writefds)) ev |= POLLOUT;
    if (exceptfds && FD_ISSET(fd, exceptfds)) ev |= POLLPRI;
    if (ev != 0) p.push_back({fd, ev, 0});
  }
  const int ms = timeout == nullptr ? -1 : static_cast<int>(timeout->tv_sec * 1000 + timeout->tv_usec / 1000);
  const int rc = FakePoll(p.data(), p.size(), ms);
  if (rc < 0) return rc;
  if (readfds) FD_ZERO(readfds);
  if (writefds) FD_ZERO(writefds);
  if (exceptfds) FD_ZERO(exceptfds);
  int count = 0;
  for (const auto& e : p) {
    if (readfds && (e.revents & (POLLIN | POLLERR | POLLHUP))) { FD_SET(e.fd, readfds); ++count; }
    if (writefds && (e.revents & POLLOUT)) { FD_SET(e.fd, writefds); ++count; }
    if (exceptfds && (e.revents & POLLPRI)) { FD_SET(e.fd, exceptfds); ++count; }
  }
  return count;
}

ssize_t read(int fd, void* buf, size_t count) {
  if (real.read == nullptr) Init();
  {
    std::lock_guard<std::mutex> lock(S().mu);
    if (Session* sess = Find(fd)) {
      // read() I/O: the next frame of the current format, at once (no pacing).
      if (sess->dead) return Fail(ENODEV);
      if (sess->pixelformat == 0) sess->pixelformat = S().cfg.formats.front();
      const auto& frames = Frames(sess->pixelformat);
      if (frames.empty()) return Fail(EIO);
      const auto& data = frames[static_cast<size_t>(S().frames_global++ % static_cast<int64_t>(frames.size()))];
      const size_t n = std::min(count, data.size());
      std::memcpy(buf, data.data(), n);
      return static_cast<ssize_t>(n);
    }
  }
  return real.read(fd, buf, count);
}

int close(int fd) {
  if (real.close == nullptr) Init();
  {
    std::lock_guard<std::mutex> lock(S().mu);
    State& s = S();
    for (auto it = s.sessions.begin(); it != s.sessions.end(); ++it) {
      if (it->fd != fd) continue;
      FreeBuffers(*it);
      Log("CLOSE fd %d delivered %lld dropped %lld eagain %lld eintr %lld violations %lld", fd,
          static_cast<long long>(s.delivered), static_cast<long long>(s.dropped), static_cast<long long>(s.eagain),
          static_cast<long long>(s.eintr), static_cast<long long>(s.violations));
      s.sessions.erase(it);
      break;
    }
  }
  return real.close(fd);
}

}  // extern "C"
