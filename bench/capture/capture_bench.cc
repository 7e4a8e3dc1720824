// Throughput of the capture daemon's whole frame path against a bare libapriltag loop over the same decoded
// frames, in the same run (target: daemon >= 0.95x bare).
//   BM_BareLibapriltag/W/H/decimate : apriltag_detector_detect on pre-decoded grey frames, nothing else
//   BM_DaemonYuyv/W/H/decimate      : CaptureDaemon::Step() on an in-memory YUYV source: YUYV -> grey convert,
//                                     detect, fill tag_frame_t, encode, publish on memq://, drain the bus
//   BM_DaemonPng/W/H/decimate       : the same from PNG bytes (adds PNG decoding; for scale, not the target)
//   BM_PairedYuyv/W/H/decimate      : bare and daemon alternating frame by frame; counter daemon_vs_bare
// Frames: 8 distinct images with 3 tags on a textured background. Detector: 1 thread, defaults otherwise.
#include <benchmark/benchmark.h>

#include <time.h>

#include <chrono>
#include <map>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/capture_daemon.h"
#include "capture/image_decode.h"
#include "common/logging.h"
#include "common/time.h"
#include "tag_scene.h"

namespace rigrecon::capture {
namespace {

constexpr int kNumFrames = 8;

struct Frames {
  std::vector<cv::Mat> gray;
  std::vector<std::vector<uint8_t>> yuyv;
  std::vector<std::vector<uint8_t>> png;
};

const Frames& GetFrames(int w, int h) {
  static std::map<std::pair<int, int>, Frames> cache;
  auto& f = cache[{w, h}];
  if (!f.gray.empty()) return f;
  cv::RNG rng(42);
  for (int i = 0; i < kNumFrames; ++i) {
    auto tags = testing::DefaultTags(w, h, 3 * i);
    cv::Mat image = testing::MakeTagScene(w, h, &tags);
    // Texture and noise so the segmentation has real work to do, as in a camera image.
    cv::Mat noise(h, w, CV_8UC1);
    rng.fill(noise, cv::RNG::NORMAL, 0, 6);
    cv::Mat texture(h, w, CV_8UC1);
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) texture.at<uint8_t>(r, c) = static_cast<uint8_t>(((r / 16 + c / 16) % 2) * 20);
    }
    image = image + texture / 2 + noise;
    f.gray.push_back(image);
    std::vector<uint8_t> yuyv(static_cast<std::size_t>(2 * w * h));
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        yuyv[static_cast<std::size_t>(2 * (r * w + c))] = image.at<uint8_t>(r, c);
        yuyv[static_cast<std::size_t>(2 * (r * w + c) + 1)] = 128;
      }
    }
    f.yuyv.push_back(std::move(yuyv));
    std::vector<uint8_t> png;
    cv::imencode(".png", image, png);
    f.png.push_back(std::move(png));
  }
  return f;
}

// An in-memory source that hands out raw frames the way the v4l2 backend does (ConvertRawFrame) or decodes
// PNG bytes the way the images backend does (DecodeImageBuffer).
class MemorySource : public FrameSource {
 public:
  MemorySource(const Frames& frames, int w, int h, bool png) : frames_(frames), w_(w), h_(h), png_(png) {}
  std::string Backend() const override { return "memory"; }
  std::string Description() const override { return "bench"; }
  int PollFd() const override { return -1; }
  int64_t NextReadMonotonic() const override { return 0; }
  ReadResult Read(Frame* frame) override {
    ReadResult r;
    const std::size_t i = next_++ % frames_.yuyv.size();
    frame->capture_utime = NowUtime();
    std::string error;
    const bool ok = png_ ? DecodeImageBuffer(frames_.png[i], "bench.png", &frame->gray, &error)
                         : ConvertRawFrame(PixelFormat::kYuyv, frames_.yuyv[i].data(), frames_.yuyv[i].size(), w_,
                                           h_, 2 * w_, &frame->gray, &error);
    r.status = ok ? ReadStatus::kFrame : ReadStatus::kBadFrame;
    frame->utime = frame->capture_utime;
    frame->source = "bench";
    return r;
  }

 private:
  const Frames& frames_;
  int w_, h_;
  bool png_;
  std::size_t next_ = 0;
};

void BM_BareLibapriltag(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Frames& frames = GetFrames(w, h);
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family, 2);
  td->quad_decimate = static_cast<float>(state.range(2));
  td->nthreads = 1;
  std::size_t i = 0;
  int64_t detections = 0;
  for (auto _ : state) {
    const cv::Mat& g = frames.gray[i++ % frames.gray.size()];
    image_u8_t im{.width = g.cols, .height = g.rows, .stride = static_cast<int32_t>(g.step[0]),
                  .buf = const_cast<uint8_t*>(g.ptr<uint8_t>())};
    zarray_t* d = apriltag_detector_detect(td, &im);
    detections += zarray_size(d);
    apriltag_detections_destroy(d);
  }
  state.counters["tags_per_frame"] = static_cast<double>(detections) / static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
  apriltag_detector_destroy(td);
  tag36h11_destroy(family);
}

void DaemonPath(benchmark::State& state, bool png) {
  SetLogLevel("warn");
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Frames& frames = GetFrames(w, h);
  DaemonOptions o;
  o.camera_id = "bench";
  o.source.backend = "images";  // not used: the source is given
  o.source.source = "memory";
  o.detector.quad_decimate = static_cast<double>(state.range(2));
  o.detector.max_hamming = 2;  // as the bare loop: same table, no filtering
  o.lcm_url = "memq://";
  CaptureDaemon daemon(o, std::make_unique<MemorySource>(frames, w, h, png));
  int64_t received = 0;
  daemon.Bus().Subscribe<rigrecon::tag_frame_t>(daemon.TagsChannel(),
                                                [&](const rigrecon::tag_frame_t&, const bus::ReceiveInfo&) { ++received; });
  for (auto _ : state) {
    daemon.Step();
    daemon.DrainBus();
  }
  const DaemonStats s = daemon.Stats();
  if (s.published != static_cast<int64_t>(state.iterations()) || received != s.published) {
    state.SkipWithError("frames were lost on the way");
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_DaemonYuyv(benchmark::State& state) { DaemonPath(state, false); }
void BM_DaemonPng(benchmark::State& state) { DaemonPath(state, true); }

// Paired: each iteration runs the bare libapriltag loop body and the daemon's Step() on the same frame
// index, back to back, so load from other processes hits both alike. Counters: thread-CPU ms per frame of
// each and
// daemon_vs_bare = bare time / daemon time (the daemon's throughput relative to bare libapriltag).
void BM_PairedYuyv(benchmark::State& state) {
  SetLogLevel("warn");
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Frames& frames = GetFrames(w, h);
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, family, 2);
  td->quad_decimate = static_cast<float>(state.range(2));
  td->nthreads = 1;
  DaemonOptions o;
  o.camera_id = "bench";
  o.source.source = "memory";
  o.detector.quad_decimate = static_cast<double>(state.range(2));
  o.detector.max_hamming = 2;
  o.lcm_url = "memq://";
  CaptureDaemon daemon(o, std::make_unique<MemorySource>(frames, w, h, false));
  std::size_t i = 0;
  double bare_s = 0, daemon_s = 0;
  // Thread CPU time: the detector runs in this thread (nthreads 1), and CPU time is not inflated when the
  // scheduler gives the core to another process in the middle of one side of the pair.
  auto now = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  for (auto _ : state) {
    const cv::Mat& g = frames.gray[i++ % frames.gray.size()];
    const double t0 = now();
    image_u8_t im{.width = g.cols, .height = g.rows, .stride = static_cast<int32_t>(g.step[0]),
                  .buf = const_cast<uint8_t*>(g.ptr<uint8_t>())};
    zarray_t* d = apriltag_detector_detect(td, &im);
    apriltag_detections_destroy(d);
    const double t1 = now();
    daemon.Step();
    daemon.DrainBus();
    const double t2 = now();
    bare_s += t1 - t0;
    daemon_s += t2 - t1;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["bare_ms"] = 1e3 * bare_s / n;
  state.counters["daemon_ms"] = 1e3 * daemon_s / n;
  state.counters["daemon_vs_bare"] = bare_s / daemon_s;
  apriltag_detector_destroy(td);
  tag36h11_destroy(family);
}

void Sizes(benchmark::internal::Benchmark* b) {
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1280, 720}}) {
    for (int d : {1, 2}) b->Args({w, h, d});
  }
  b->ArgNames({"w", "h", "decimate"})->Unit(benchmark::kMillisecond)->MinTime(1.0);
}

BENCHMARK(BM_PairedYuyv)->Apply(Sizes);
BENCHMARK(BM_BareLibapriltag)->Apply(Sizes);
BENCHMARK(BM_DaemonYuyv)->Apply(Sizes);
BENCHMARK(BM_DaemonPng)->Apply(Sizes);

}  // namespace
}  // namespace rigrecon::capture

BENCHMARK_MAIN();
