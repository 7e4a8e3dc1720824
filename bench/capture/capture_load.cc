// Load of one capture daemon: the real rigrecon-capture binary on the fake V4L2 device (LD_PRELOAD) at
// W x H @ FPS YUYV for D seconds, publishing on LCM's file:// provider. Prints CPU (% of one core, from
// /proc/<pid>/stat), peak and final RSS (/proc/<pid>/status), frames, drops, and latency percentiles:
//   dequeue -> published : tag_frame_t.capture_utime to the log's receive stamp of the message
//   exposure -> published: tag_frame_t.utime (driver timestamp) to the same stamp
// usage: capture_load [W H FPS SECONDS]   (default 640 480 30 20)
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <opencv2/core.hpp>

#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/tag_frame_t.hpp"
#include "subprocess.h"
#include "tag_scene.h"

using namespace rigrecon::capture::testing;

namespace {

double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = s.rfind(')');
  std::istringstream is(s.substr(close + 2));
  std::string field;
  long long utime = 0, stime = 0;
  for (int i = 3; i <= 15; ++i) {
    is >> field;
    if (i == 14) utime = std::stoll(field);
    if (i == 15) stime = std::stoll(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

long StatusKb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  const int w = argc > 1 ? std::atoi(argv[1]) : 640, h = argc > 2 ? std::atoi(argv[2]) : 480;
  const double fps = argc > 3 ? std::atof(argv[3]) : 30, seconds = argc > 4 ? std::atof(argv[4]) : 20;
  const std::string dir = MakeTempDir("capture-load");
  cv::RNG rng(42);
  for (int i = 0; i < 8; ++i) {
    auto tags = DefaultTags(w, h, 3 * i);
    cv::Mat image = MakeTagScene(w, h, &tags);
    cv::Mat noise(h, w, CV_8UC1);
    rng.fill(noise, cv::RNG::NORMAL, 0, 6);
    image = image + noise;
    char stem[64];
    std::snprintf(stem, sizeof stem, "/frame_%02d", i);
    WriteRawFrames(image, dir + stem);
  }
  const std::map<std::string, std::string> env = {
      {"LD_PRELOAD", BinDir() + "/../lib/librigrecon_fake_v4l2.so"}, {"FAKE_V4L2_DEVICE", "/dev/video3"},
      {"FAKE_V4L2_FRAMES", dir}, {"FAKE_V4L2_WIDTH", std::to_string(w)}, {"FAKE_V4L2_HEIGHT", std::to_string(h)},
      {"FAKE_V4L2_FPS", std::to_string(fps)}};
  const Child c = Spawn({CaptureBinary(), "--camera", "load", "--device", "/dev/video3", "--pixel-format", "YUYV",
                         "--width", std::to_string(w), "--height", std::to_string(h), "--fps", std::to_string(fps),
                         "--lcm-url", "file://" + dir + "/bus.lcm?mode=w", "--log-level", "warn"},
                        env, "", dir + "/stderr.txt");
  std::this_thread::sleep_for(std::chrono::seconds(2));  // warm-up: libraries loaded, stream running
  const double cpu0 = CpuSeconds(c.pid);
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const double cpu1 = CpuSeconds(c.pid);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long rss = StatusKb(c.pid, "VmRSS"), hwm = StatusKb(c.pid, "VmHWM"), anon = StatusKb(c.pid, "RssAnon");
  ::kill(c.pid, SIGTERM);
  const auto code = WaitExit(c.pid, 5);
  std::vector<double> deq, exp, det;
  int64_t frames = 0, dropped = 0;
  for (const auto& m : ReadLcmLog(dir + "/bus.lcm")) {
    if (m.channel == "TAGS_load") {
      rigrecon::tag_frame_t f;
      if (f.decode(m.data.data(), 0, static_cast<int>(m.data.size())) < 0) continue;
      deq.push_back(1e-3 * static_cast<double>(m.timestamp - f.capture_utime));
      exp.push_back(1e-3 * static_cast<double>(m.timestamp - f.utime));
      det.push_back(1e-3 * f.detect_time_us);
      ++frames;
    } else if (m.channel == "CAPTURE_STATUS_load") {
      rigrecon::capture_status_t s;
      if (s.decode(m.data.data(), 0, static_cast<int>(m.data.size())) >= 0) dropped = s.dropped;
    }
  }
  std::printf("capture_load %dx%d@%.0f YUYV, %.1f s measured, exit %d\n", w, h, fps, wall, code ? *code : -1);
  std::printf("  frames %lld  dropped %lld\n", static_cast<long long>(frames), static_cast<long long>(dropped));
  std::printf("  CPU %.1f %% of one core   RSS %ld kB (peak %ld kB, anonymous %ld kB)\n", 100.0 * (cpu1 - cpu0) / wall,
              rss, hwm, anon);
  std::printf("  detect ms        p50 %.2f  p99 %.2f\n", Pct(det, 50), Pct(det, 99));
  std::printf("  dequeue->publish ms  p50 %.2f  p99 %.2f\n", Pct(deq, 50), Pct(deq, 99));
  std::printf("  exposure->publish ms p50 %.2f  p99 %.2f\n", Pct(exp, 50), Pct(exp, 99));
  std::filesystem::remove_all(dir);
  return code && *code == 0 ? 0 : 1;
}
