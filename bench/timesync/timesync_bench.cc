// Clock-offset estimation (lib/timesync, docs/math.md §D.2) against the planar solve of the same window, same run:
// 4 affine cameras x 8 points, 30 fps, 0.5 px noise, random phases and offsets within +-60 ms, windows of 2 s
// (60 frames, the service's default window) and 10 s (300 frames, the batch acceptance set).
//   build/bench/timesync_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cstdio>

#include <benchmark/benchmark.h>

#include "planar/planar_pipeline.h"
#include "planar/planar_result_io.h"
#include "timesync/synchronise.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {
namespace {

SyncScene BenchScene(double seconds) {
  SyncSceneOptions o = SyncRig({0, 23'000, -41'000, 57'000}, {0.0, 0.3, 0.7, 0.45}, 3);
  o.duration_s = seconds;
  o.noise_sigma_px = 0.5;
  return MakeSyncScene(o);
}

void BM_EstimateTimeOffsets(benchmark::State& state) {
  const SyncScene scene = BenchScene(static_cast<double>(state.range(0)));
  TimeOffsetSummary s;
  for (auto _ : state) {
    EstimateTimeOffsets(scene.problem, {}, &s);
    benchmark::DoNotOptimize(s.cameras.data());
  }
  state.counters["ok"] = s.IsOk() ? 1 : 0;
  if (!s.IsOk()) state.SetLabel(StatusName(s.status));
  state.counters["iterations"] = s.iterations;
  state.counters["knots"] = s.num_knots;
}

// The planar closed-form solve of the same window after synchronisation (what the offsets feed).
void BM_PlanarSolveSynchronised(benchmark::State& state) {
  const SyncScene scene = BenchScene(static_cast<double>(state.range(0)));
  std::vector<double> offsets(scene.true_offset_us.begin(), scene.true_offset_us.end());
  const io::Observations synced = SynchroniseObservations(scene.observations, offsets);
  const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(synced);
  if (!build.ok) {
    state.SkipWithError(build.message.c_str());
    return;
  }
  const planar::PlanarMotionProblem& problem = build.problem;
  planar::PlanarPipelineOptions options;
  options.Check();
  for (auto _ : state) {
    const planar::PlanarResult r = planar::SolvePlanarWindow(problem, options);
    benchmark::DoNotOptimize(r.rms_px);
  }
}

BENCHMARK(BM_EstimateTimeOffsets)->Arg(2)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanarSolveSynchronised)->Arg(2)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rigrecon::timesync

BENCHMARK_MAIN();
