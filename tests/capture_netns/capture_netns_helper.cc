// Helper of capture_netns_test.sh (multi-process over udpm in a private network namespace):
//   capture_netns_helper frames DIR N W H FPS     N PNG frames with tags + DIR/timestamps.txt at FPS
//   capture_netns_helper subscribe URL OUT T      records every tag_frame_t on TAGS_.* to OUT as
//                                                 "camera seq utime num_detections source" lines until
//                                                 SIGTERM/SIGINT or T seconds; prints "ready" first
//   capture_netns_helper check OUT N CAM... [--restarted CAM]
//       every camera delivered seq 0..N-1 in order exactly once; a restarted camera shows one restart
//       (seq back to 0) after which 0..N-1 arrive in order; prints a summary, exit 1 on failure.
#include <poll.h>
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "bus/bus.h"
#include "capture/signal_pipe.h"
#include "common/time.h"
#include "tag_scene.h"

namespace {

int Frames(const std::string& dir, int n, int w, int h, double fps) {
  std::filesystem::create_directories(dir);
  std::ofstream ts(dir + "/timestamps.txt");
  const int64_t t0 = 1700000000000000;
  for (int i = 0; i < n; ++i) {
    auto tags = rigrecon::capture::testing::DefaultTags(w, h, i % 20);
    char name[64];
    std::snprintf(name, sizeof name, "/f%04d.png", i);
    cv::imwrite(dir + name, rigrecon::capture::testing::MakeTagScene(w, h, &tags));
    ts << t0 + static_cast<int64_t>(i * 1e6 / fps) << "\n";
  }
  return 0;
}

int Subscribe(const std::string& url, const std::string& out_path, double timeout_s) {
  const int signal_fd = rigrecon::capture::SignalPipe::Install({SIGINT, SIGTERM});
  rigrecon::bus::Bus bus(url);
  std::FILE* out = std::fopen(out_path.c_str(), "w");
  if (out == nullptr) return 2;
  bus.Subscribe<rigrecon::tag_frame_t>("TAGS_.*", [out](const rigrecon::tag_frame_t& f, const rigrecon::bus::ReceiveInfo&) {
    std::fprintf(out, "%s %lld %lld %d %s\n", f.camera_id.c_str(), static_cast<long long>(f.seq),
                 static_cast<long long>(f.utime), f.num_detections, f.source.c_str());
    std::fflush(out);
  }, {}, 10000);
  std::printf("ready\n");
  std::fflush(stdout);
  const int64_t end = rigrecon::MonotonicUtime() + static_cast<int64_t>(timeout_s * 1e6);
  while (rigrecon::MonotonicUtime() < end) {
    pollfd fds[2] = {{bus.Fileno(), POLLIN, 0}, {signal_fd, POLLIN, 0}};
    if (::poll(fds, 2, 100) < 0) continue;
    if (fds[0].revents & POLLIN) bus.Drain();
    if (fds[1].revents & POLLIN) break;
  }
  bus.Drain();
  std::fclose(out);
  return 0;
}

int Check(const std::string& path, int n, const std::vector<std::string>& cams, const std::string& restarted) {
  std::map<std::string, std::vector<int64_t>> seqs;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    std::string cam;
    int64_t seq = 0, utime = 0;
    int ndet = 0;
    is >> cam >> seq >> utime >> ndet;
    if (ndet != 3) {
      std::printf("FAIL %s seq %lld: %d detections, expected 3\n", cam.c_str(), static_cast<long long>(seq), ndet);
      return 1;
    }
    seqs[cam].push_back(seq);
  }
  bool ok = true;
  for (const auto& cam : cams) {
    const auto& s = seqs[cam];
    std::size_t start = 0;
    int restarts = 0;
    for (std::size_t i = 1; i < s.size(); ++i) {
      if (s[i] < s[i - 1]) {
        ++restarts;
        start = i;
      }
    }
    // Before a restart the frames must still have come in order without gaps.
    for (std::size_t i = 1; i < start; ++i) {
      if (s[i] != s[i - 1] + 1) ok = false;
    }
    const bool is_restarted = cam == restarted;
    bool complete = s.size() - start == static_cast<std::size_t>(n);
    for (std::size_t i = start; complete && i < s.size(); ++i) complete = s[i] == static_cast<int64_t>(i - start);
    const bool cam_ok = complete && restarts == (is_restarted ? 1 : 0) && (!is_restarted || start > 0);
    std::printf("%s %s: %zu messages, %d restart(s), after the last start %zu of %d in order%s\n",
                cam_ok ? "ok  " : "FAIL", cam.c_str(), s.size(), restarts, s.size() - start, n,
                is_restarted ? " (killed with SIGKILL and restarted)" : "");
    ok = ok && cam_ok;
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.size() == 6 && a[0] == "frames") return Frames(a[1], std::stoi(a[2]), std::stoi(a[3]), std::stoi(a[4]), std::stod(a[5]));
    if (a.size() == 4 && a[0] == "subscribe") return Subscribe(a[1], a[2], std::stod(a[3]));
    if (a.size() >= 4 && a[0] == "check") {
      std::vector<std::string> cams;
      std::string restarted;
      for (std::size_t i = 3; i < a.size(); ++i) {
        if (a[i] == "--restarted" && i + 1 < a.size()) {
          restarted = a[++i];
        } else {
          cams.push_back(a[i]);
        }
      }
      return Check(a[1], std::stoi(a[2]), cams, restarted);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "capture_netns_helper: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "usage: see the header of capture_netns_helper.cc\n");
  return 2;
}
