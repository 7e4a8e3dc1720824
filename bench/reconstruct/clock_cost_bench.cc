// reconstruct_clock_cost_bench: what the live clock-offset estimation (lib/reconstruct/clock_estimator.h,
// docs/math.md §D.4) costs the reconstruction service, against the planar window solves of the same run: the
// Reconstructor in-process (every solve inline, as in replay) with the real solvers on the synthetic rig of
// lib/reconstruct/testing, offsets not configured. Prints the planar per-window time, the per-estimate time and
// the estimation's cost amortised per planar window (its total / the number of windows). Quoted in
// bench/RESULTS.md. --rig table: rigrecon-synth's `table` preset (perspective cameras with intrinsics, untold
// offsets) instead, where each estimate also runs the perspective refinement (docs/math.md §D.5): its part is
// printed separately.
#include <algorithm>
#include <cstdio>
#include <numeric>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/percentiles.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"
#include "reconstruct/testing/observation_events.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

#include <filesystem>
#include <unistd.h>

namespace {

// Nearest-rank percentile (common/percentiles.h) of every value.
double Pct(const std::vector<double>& v, double p) {
  rigrecon::RecentSamples r(std::max<std::size_t>(1, v.size()));
  for (double x : v) r.Add(x);
  return r.Percentile(p);
}

double Sum(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Cost of the live clock-offset estimation against the planar window solves, same run"};
  double seconds = 30, noise = 0.5;
  int max_points = 12;
  int64_t period_us = 2'000'000, history_us = 8'000'000;
  app.add_option("--seconds", seconds, "seconds of data (4 cameras x 30 fps)");
  app.add_option("--noise", noise, "pixel noise sigma");
  app.add_option("--max-points", max_points, "reconstruct.clock.max_points");
  app.add_option("--period-us", period_us, "reconstruct.clock.period_us");
  app.add_option("--history-us", history_us, "reconstruct.clock.history_us");
  std::string rig_name = "affine";
  app.add_option("--rig", rig_name, "affine (lib/reconstruct/testing) or table (rigrecon-synth preset, perspective)")
      ->check(CLI::IsMember({"affine", "table"}));
  CLI11_PARSE(app, argc, argv);
  using namespace rigrecon::reconstruct;
  testing::SceneOptions so;
  so.duration_s = seconds;
  so.noise_px = noise;
  so.clock_offset_us = {12'000, 45'333, -21'000, 58'000};
  const testing::SyntheticRig rig(so);
  rigrecon::config::RigConfig cfg = rig.Config(60, 10, /*configure_offsets=*/false);
  std::vector<Event> events;
  std::filesystem::path table_dir;  // removed at the end (the rig's checks read the calibration files)
  if (rig_name == "table") {
    rigrecon::synth::SynthOptions to = rigrecon::synth::PresetOptions("table");
    to.duration_s = seconds;
    to.observation_noise_px = noise;
    to.clock_offsets_us = so.clock_offset_us;
    const std::filesystem::path dir = table_dir =
        std::filesystem::temp_directory_path() / ("clock_cost_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    rigrecon::synth::WriteRig(to, dir.string(), /*images=*/false);
    cfg = rigrecon::config::LoadRigConfig((dir / "rig.yaml").string());
    for (auto& c : cfg.cameras) c.clock_offset_us = 0;  // not told
    events = testing::TagFrameEvents(rigrecon::io::ReadObservations((dir / "observations.json").string()), cfg);
  } else {
    for (const auto& e : rig.Events()) events.push_back({e.timestamp, e.channel, e.data});
  }
  cfg.reconstruct.keyframe_history = 600;
  cfg.tags.reference_id.reset();  // planar only: the figure to compare with
  cfg.reconstruct.clock.max_points = max_points;
  cfg.reconstruct.clock.period_us = period_us;
  cfg.reconstruct.clock.history_us = history_us;
  cfg.Check();
  SolverSet solvers = MakeSolvers(cfg);
  MemorySink sink;
  int64_t now = 0;
  rigrecon::bus::MessageRouter router;
  ReconstructorOptions ro;
  ro.deterministic = true;
  Reconstructor rec(cfg, ro, solvers.planar.get(), nullptr, &sink, [&now] { return now; });
  rec.Attach(&router);
  ReplayEvents(events, &router, &rec, &now);
  const ReconstructorStats& st = rec.stats();
  const ClockEstimator& clk = rec.clock_estimator();
  const auto windows = static_cast<double>(std::max<std::size_t>(1, st.solve_ms.size()));
  std::printf("data: %s rig, %.0f s, 4 cameras x 30 fps, noise %.2f px, F 60 S 10, clock max_points %d period %.1f s "
              "history %.1f s\n", rig_name.c_str(), seconds, noise, max_points, static_cast<double>(period_us) * 1e-6, static_cast<double>(history_us) * 1e-6);
  std::printf("planar windows: %zu; per window wall p50 %.2f ms p99 %.2f ms, cpu p50 %.2f ms p99 %.2f ms, cpu total %.0f ms\n",
              st.solve_ms.size(), Pct(st.solve_ms, 50), Pct(st.solve_ms, 99), Pct(st.solve_cpu_ms, 50),
              Pct(st.solve_cpu_ms, 99), Sum(st.solve_cpu_ms));
  std::printf("clock estimates: %zu (%lld applied); per estimate wall p50 %.1f ms p99 %.1f ms, cpu p50 %.1f ms p99 %.1f ms, "
              "cpu total %.0f ms\n",
              clk.all_estimate_ms().size(), static_cast<long long>(clk.applied()), Pct(clk.all_estimate_ms(), 50),
              Pct(clk.all_estimate_ms(), 99), Pct(clk.all_estimate_cpu_ms(), 50), Pct(clk.all_estimate_cpu_ms(), 99),
              Sum(clk.all_estimate_cpu_ms()));
  std::printf("estimation amortised per planar window: %.2f ms cpu = %.2fx the planar window's mean cpu %.2f ms\n",
              Sum(clk.all_estimate_cpu_ms()) / windows,
              Sum(clk.all_estimate_cpu_ms()) / std::max(1e-9, Sum(st.solve_cpu_ms)), Sum(st.solve_cpu_ms) / windows);
  if (!clk.all_perspective_ms().empty())
    std::printf("of which the perspective refinement (docs/math.md §D.5): %zu estimates, wall p50 %.1f ms p99 %.1f ms, "
                "total %.0f ms = %.2fx the planar windows' wall total %.0f ms (per window %.2f ms)\n",
                clk.all_perspective_ms().size(), Pct(clk.all_perspective_ms(), 50), Pct(clk.all_perspective_ms(), 99),
                Sum(clk.all_perspective_ms()), Sum(clk.all_perspective_ms()) / std::max(1e-9, Sum(st.solve_ms)),
                Sum(st.solve_ms), Sum(clk.all_perspective_ms()) / windows);
  const auto& last = sink.status.back();
  std::printf("final: clock state %s, offsets (vs cam0) %.0f %.0f %.0f us (truth %lld %lld %lld), trajectory RMS %.3f px\n",
              last.clock_state.c_str(), last.clock_offset_us[1] - last.clock_offset_us[0],
              last.clock_offset_us[2] - last.clock_offset_us[0], last.clock_offset_us[3] - last.clock_offset_us[0],
              static_cast<long long>(so.clock_offset_us[1] - so.clock_offset_us[0]),
              static_cast<long long>(so.clock_offset_us[2] - so.clock_offset_us[0]),
              static_cast<long long>(so.clock_offset_us[3] - so.clock_offset_us[0]), rec.RigEstimate().rms_px);
  if (!table_dir.empty()) std::filesystem::remove_all(table_dir);
  return 0;
}
