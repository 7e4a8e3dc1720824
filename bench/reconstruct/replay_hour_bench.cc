// reconstruct_replay_hour_bench: an hour (or --minutes) of 4 cameras x 30 fps of tag frames through the
// Reconstructor in-process, generated minute by minute (so the generator's memory does not count), with the
// real solvers. Prints per minute: RSS, windows, median / p99 window time (keyframe selection + planar +
// reference plane + continuity), so "flat over an hour" can be read off. Output quoted in bench/RESULTS.md.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace {

double RssMb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size())));
  return v[i];
}

class NullSink : public rigrecon::reconstruct::ResultSink {
 public:
  void OnPlanar(const rigrecon::planar_motion_t& m) override { ok += m.status == 0; ++n; }
  void OnRefplane(const rigrecon::refplane_t& m) override { rok += m.status == 0; ++rn; }
  void OnStatus(const rigrecon::reconstruct_status_t&) override {}
  int64_t n = 0, ok = 0, rn = 0, rok = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Hour-equivalent in-process replay of the reconstruction service"};
  int minutes = 60, window = 60, step = 10, history = 600;
  double noise = 0.5;
  bool no_refplane = false;
  app.add_option("--minutes", minutes, "minutes of data");
  app.add_option("--window", window, "F");
  app.add_option("--step", step, "S");
  app.add_option("--history", history, "keyframe_history");
  app.add_option("--noise", noise, "pixel noise sigma");
  app.add_flag("--no-refplane", no_refplane, "planar solver only");
  CLI11_PARSE(app, argc, argv);
  using namespace rigrecon::reconstruct;
  testing::SceneOptions so;
  so.duration_s = 60;
  so.noise_px = noise;
  const int64_t origin = so.start_utime;
  testing::SyntheticRig first(so);
  rigrecon::config::RigConfig cfg = first.Config(window, step);
  cfg.reconstruct.keyframe_history = history;
  if (no_refplane) cfg.tags.reference_id.reset();
  SolverSet solvers = MakeSolvers(cfg);
  NullSink sink;
  int64_t now = 0;
  rigrecon::bus::MessageRouter router;
  ReconstructorOptions ro;
  ro.deterministic = true;
  Reconstructor rec(cfg, ro, solvers.planar.get(), solvers.refplane.get(), &sink, [&now] { return now; });
  rec.Attach(&router);
  std::printf("minute  rss_mb  windows  ok  wall_ms_p50  wall_ms_p99  cpu_ms_p50  cpu_ms_p99  refplane_ok/solves  "
              "trajectory_frames\n");
  std::size_t done = 0;
  for (int m = 0; m < minutes; ++m) {
    testing::SceneOptions chunk = so;
    chunk.start_utime = origin + static_cast<int64_t>(m) * 60'000'000;
    chunk.motion_origin_utime = origin;
    chunk.first_seq = static_cast<int64_t>(m) * 1800;
    chunk.seed = static_cast<uint32_t>(m + 1);
    const auto events = testing::SyntheticRig(chunk).Events();
    const int64_t ok_before = sink.ok;
    for (const auto& e : events) {
      now = e.timestamp;
      router.Dispatch(e.data.data(), e.data.size(), rigrecon::bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()});
      rec.Tick();
    }
    const auto& all = rec.stats().solve_ms;
    const auto& cpu_all = rec.stats().solve_cpu_ms;
    std::vector<double> mine(all.begin() + static_cast<std::ptrdiff_t>(done), all.end());
    std::vector<double> cpu(cpu_all.begin() + static_cast<std::ptrdiff_t>(done), cpu_all.end());
    done = all.size();
    if (m < 3 || m % 10 == 9 || m == minutes - 1) {
      std::printf("%6d  %6.1f  %7zu  %3ld  %11.2f  %11.2f  %10.2f  %10.2f  %8ld/%-8ld  %zu\n", m + 1, RssMb(),
                  mine.size(), static_cast<long>(sink.ok - ok_before), Pct(mine, 50), Pct(mine, 99), Pct(cpu, 50),
                  Pct(cpu, 99), static_cast<long>(sink.rok),
                  static_cast<long>(sink.rn), rec.trajectory().size());
      std::fflush(stdout);
    }
  }
  rec.Finish();
  std::printf("total: %ld windows, %ld OK; final estimate %s, trajectory RMS %.3f px\n", static_cast<long>(sink.n),
              static_cast<long>(sink.ok), rigrecon::planar::StatusName(rec.RigEstimate().status), rec.RigEstimate().rms_px);
  return 0;
}
