// reconstruct_window_prep_bench: what the service's main thread does for one window before the solver starts
// (Reconstructor::SolveWindow -> PreparePlanar, docs/architecture.md §1 stages 3-4): keyframe selection over the
// history (SelectKeyframes), the planar solver's observations (PlanarObservations) and the warm start from the
// accumulated rig estimate (WarmStartFromRig: one PoseFromCameras per keyframe), and the trajectory's pose of one
// new frame. All of it is in the window time the service reports, on the realistic rig: rigrecon-synth's `table`
// preset (4 perspective cameras, 20 s, 0.2 px), synchronised by the service's FrameSynchronizer, the rig's window
// (F 60) and a 600-frame history, the rig estimate from one perspective window solve a second earlier.
//   build/bench/reconstruct_window_prep_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Quoted in bench/RESULTS.md (session 20).
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <benchmark/benchmark.h>

#include "config/rig_config.h"
#include "io/observations.h"
#include "planar/planar_alignment.h"
#include "planar/planar_pipeline.h"
#include "reconstruct/continuity.h"
#include "reconstruct/keyframes.h"
#include "reconstruct/solver_inputs.h"
#include "reconstruct/testing/observation_events.h"
#include "rigrecon/tag_frame_t.hpp"
#include "sync/frame_synchronizer.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace rigrecon::reconstruct {
namespace {

struct PrepScene {
  config::RigConfig cfg;
  std::deque<sync::SyncedFrame> history;  // the newest keyframe_history synchronised frames
  std::deque<KeyframePoints> flat;        // the same in the selection's layout, as SlidingWindow keeps it
  WindowContext context;
  RigModel rig;
  std::vector<int> keyframes;
};

const PrepScene& Scene() {
  static const std::unique_ptr<PrepScene> scene = [] {
    auto s = std::make_unique<PrepScene>();
    synth::SynthOptions to = synth::PresetOptions("table");
    to.duration_s = 20;
    to.observation_noise_px = 0.2;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("window_prep_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    synth::WriteRig(to, dir.string(), /*images=*/false);
    s->cfg = config::LoadRigConfig((dir / "rig.yaml").string());
    const io::Observations obs = io::ReadObservations((dir / "observations.json").string());
    std::filesystem::remove_all(dir);
    s->cfg.reconstruct.keyframe_history = 600;

    s->context = MakeWindowContext(s->cfg);
    sync::FrameSynchronizer sync(MakeSyncOptions(s->cfg));
    auto keep = [&](std::vector<sync::SyncedFrame> frames) {
      for (auto& f : frames) {
        s->history.push_back(std::move(f));
        if (static_cast<int>(s->history.size()) > s->cfg.reconstruct.keyframe_history) s->history.pop_front();
      }
    };
    for (const Event& e : testing::TagFrameEvents(obs, s->cfg)) {  // as Reconstructor::OnTagFrame takes them
      tag_frame_t m;
      m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
      sync.Add(m.camera_id, m.utime, m.seq, RolePoints(m, s->context));
      keep(sync.Poll());
    }
    keep(sync.Flush());
    for (const sync::SyncedFrame& f : s->history) s->flat.push_back(FlatPoints(f));

    // The rig estimate from the window of one second earlier (as live, where the estimate predates the window).
    std::deque<sync::SyncedFrame> earlier(s->history.begin(), s->history.end() - 30);
    const std::vector<int> earlier_keys =
        SelectKeyframes(earlier, s->cfg.reconstruct.window, s->cfg.reconstruct.keyframe_min_coverage).indices;
    s->keyframes = SelectKeyframes(s->history, s->cfg.reconstruct.window, s->cfg.reconstruct.keyframe_min_coverage).indices;
    const PlanarInput in = PlanarObservations(earlier, earlier_keys, s->context);
    const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(in.obs);
    if (!build.ok) throw std::runtime_error("window_prep_bench: " + build.message);
    planar::PlanarPipelineOptions po = WindowPlanarOptions(s->cfg.reconstruct);
    UsePerspectiveWhereCalibrated(s->cfg, &po);
    const planar::PlanarResult r = planar::SolvePlanarWindow(build.problem, po);
    if (!r.ok()) throw std::runtime_error("window_prep_bench: the rig estimate's window is " + r.BriefReport());
    MergeIntoRig(planar::ToAxisFrame(r.solution), &s->rig);
    std::fprintf(stderr, "window_prep_bench: %zu frames in the history, %zu keyframes, %zu cameras, window %s\n",
                 s->history.size(), s->keyframes.size(), s->rig.cameras.size(), r.BriefReport().c_str());
    return s;
  }();
  return *scene;
}

void BM_SelectKeyframes(benchmark::State& state) {
  const PrepScene& s = Scene();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        SelectKeyframes(s.flat, s.cfg.reconstruct.window, s.cfg.reconstruct.keyframe_min_coverage));
  }
}
BENCHMARK(BM_SelectKeyframes)->Unit(benchmark::kMillisecond);

// What SlidingWindow::Add adds per synchronised frame for the selection's layout (S = 10 frames per window).
void BM_FlatPoints(benchmark::State& state) {
  const PrepScene& s = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(FlatPoints(s.history.back()));
}
BENCHMARK(BM_FlatPoints)->Unit(benchmark::kMicrosecond);

void BM_PlanarObservations(benchmark::State& state) {
  const PrepScene& s = Scene();
  for (auto _ : state) benchmark::DoNotOptimize(PlanarObservations(s.history, s.keyframes, s.context));
}
BENCHMARK(BM_PlanarObservations)->Unit(benchmark::kMillisecond);

void BM_WarmStartFromRig(benchmark::State& state) {
  const PrepScene& s = Scene();
  for (auto _ : state) {
    const auto init = WarmStartFromRig(s.rig, s.history, s.keyframes, s.context);
    if (!init) state.SkipWithError("no warm start");
    benchmark::DoNotOptimize(init);
  }
}
BENCHMARK(BM_WarmStartFromRig)->Unit(benchmark::kMillisecond);

// The trajectory's pose of one synchronised frame (Trajectory::Extend, ten per window at S = 10).
void BM_PoseFromCameras(benchmark::State& state) {
  const PrepScene& s = Scene();
  const sync::SyncedFrame& f = s.history.back();
  for (auto _ : state) {
    const auto pose = PoseFromCameras(s.rig, s.context.camera_ids, f.points, f.utime);
    if (!pose) state.SkipWithError("no pose");
    benchmark::DoNotOptimize(pose);
  }
}
BENCHMARK(BM_PoseFromCameras)->Unit(benchmark::kMicrosecond);

// All of the main thread's preparation of one window, as PreparePlanar runs it.
void BM_PrepareWindow(benchmark::State& state) {
  const PrepScene& s = Scene();
  for (auto _ : state) {
    const KeyframeSelection sel =
        SelectKeyframes(s.flat, s.cfg.reconstruct.window, s.cfg.reconstruct.keyframe_min_coverage);
    benchmark::DoNotOptimize(PlanarObservations(s.history, sel.indices, s.context));
    benchmark::DoNotOptimize(WarmStartFromRig(s.rig, s.history, sel.indices, s.context));
  }
}
BENCHMARK(BM_PrepareWindow)->Unit(benchmark::kMillisecond);

// For scale: the window's solve that follows on the planar worker (warm start, as live: the service's
// real-time settings, its refine budget and `state.range(0)` solver threads).
void BM_WarmWindowSolve(benchmark::State& state) {
  const PrepScene& s = Scene();
  const PlanarInput in = PlanarObservations(s.history, s.keyframes, s.context);
  const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(in.obs);
  const config::ReconstructConfig& rc = s.cfg.reconstruct;
  planar::PlanarPipelineOptions po = WindowPlanarOptions(rc);  // as Reconstructor::PreparePlanar
  UsePerspectiveWhereCalibrated(s.cfg, &po);
  po.time_budget_ms = rc.live_refine_budget_ms;
  po.perspective.num_threads = static_cast<int>(state.range(0));
  po.initial = WarmStartFromRig(s.rig, s.history, s.keyframes, s.context);
  for (auto _ : state) {
    const planar::PlanarResult r = planar::SolvePlanarWindow(build.problem, po);
    if (!r.ok() || r.refined_from != planar::PlanarRefinedFrom::kWarmStart) state.SkipWithError("not a warm OK window");
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_WarmWindowSolve)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rigrecon::reconstruct

BENCHMARK_MAIN();
