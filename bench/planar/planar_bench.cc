// Planar-motion solver benchmarks (issue 3):
//   * whole closed-form solve vs one full thin BDCSVD of W (the naive baseline), K=4 cameras x 20 points,
//     F = 60 and 300, 0.5 px noise: build/bench/planar_bench --benchmark_repetitions=9
//     --benchmark_report_aggregates_only=true
//   * the cold perspective solve of a table-rig start-up window (tests/data/planar/table_cold_window.json) with
//     and without the tag-pose start, and that start alone: --benchmark_filter='ColdWindow|TagPoseStart'
//   * accuracy table (RMS, motion/camera/point errors vs sigma, closed form and refined, affine and perspective):
//     build/bench/planar_bench --accuracy
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include <Eigen/Dense>
#include <benchmark/benchmark.h>

#include "planar/planar_alignment.h"
#include "planar/planar_refinement.h"
#include "planar/perspective_scene.h"
#include "planar/perspective_solver.h"
#include "planar/perspective_tag_start.h"
#include "planar/perspective_window.h"
#include "planar/planar_pipeline.h"
#include "planar/planar_scene.h"
#include "planar/planar_solver.h"
#include "io/observations.h"

namespace rigrecon::planar {
namespace {

PlanarScene BenchScene(int F) {
  PlanarSceneOptions o;
  o.num_cameras = 4;
  o.num_points_per_camera = 20;
  o.num_frames = F;
  o.noise_sigma_px = 0.5;
  o.seed = 11;
  return MakePlanarScene(o);
}

void BM_ClosedFormSolve(benchmark::State& state) {
  const PlanarScene scene = BenchScene(static_cast<int>(state.range(0)));
  PlanarMotionOptions options;
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  for (auto _ : state) {
    SolvePlanarMotion(scene.problem, options, &sol, &sum);
    benchmark::DoNotOptimize(sol.angle.data());
  }
  if (!sum.ok()) state.SkipWithError(sum.message.c_str());
  state.counters["rms_px"] = sum.rms_px;
  state.counters["iters"] = sum.subspace_iterations;
}

void BM_ClosedFormSolveFullSvd(benchmark::State& state) {
  const PlanarScene scene = BenchScene(static_cast<int>(state.range(0)));
  PlanarMotionOptions options;
  options.factorization = PlanarFactorization::kFullSvd;
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  for (auto _ : state) {
    SolvePlanarMotion(scene.problem, options, &sol, &sum);
    benchmark::DoNotOptimize(sol.angle.data());
  }
  if (!sum.ok()) state.SkipWithError(sum.message.c_str());
}

void BM_ThinBdcsvdOfW(benchmark::State& state) {
  const PlanarScene scene = BenchScene(static_cast<int>(state.range(0)));
  Eigen::MatrixXd W(scene.problem.utimes.size(), 160);
  int c = 0;
  for (const auto& cam : scene.problem.cameras) {
    W.middleCols(c, cam.W.cols()) = cam.W;
    c += static_cast<int>(cam.W.cols());
  }
  for (auto _ : state) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(W, Eigen::ComputeThinU | Eigen::ComputeThinV);
    benchmark::DoNotOptimize(svd.singularValues().data());
  }
}

// Arg 0: frames; arg 1: Levenberg-Marquardt iteration cap (0 = the library default; the live service uses 10).
void BM_Refine(benchmark::State& state) {
  const PlanarScene scene = BenchScene(static_cast<int>(state.range(0)));
  PlanarMotionSolution sol;
  PlanarMotionSummary sum;
  SolvePlanarMotion(scene.problem, {}, &sol, &sum);
  PlanarRefineOptions ro;
  if (state.range(1) > 0) ro.max_iterations = static_cast<int>(state.range(1));
  PlanarRefineSummary rs;
  for (auto _ : state) {
    PlanarMotionSolution s = sol;
    RefinePlanarMotion(scene.problem, ro, &s, &rs);
    benchmark::DoNotOptimize(s.angle.data());
  }
  state.counters["rms_before"] = rs.initial_rms_px;
  state.counters["rms_after"] = rs.final_rms_px;
  state.counters["iterations"] = rs.iterations;
  state.counters["ms_per_iteration"] = rs.time_ms / std::max(rs.iterations, 1);
}

// Perspective model (docs/math.md §D.1), one window of 4 cameras x 20 points, F = 60, sigma = 0.5 px, cameras at
// 6 object half-sizes with 90 deg radtan lenses.
PerspectiveScene PerspectiveBenchScene() {
  PerspectiveSceneOptions o;
  o.num_cameras = 4;
  o.num_points_per_camera = 20;
  o.num_frames = 60;
  o.camera_distance = 6.0;
  o.fov_deg = 90.0;
  o.lens = SceneLens::kRadtan;
  o.noise_sigma_px = 0.5;
  o.seed = 11;
  return MakePerspectiveScene(o);
}

// The perspective bundle adjustment from a warm start (the true parameters: what a window seeded by the previous
// window's estimate starts from), to convergence. Arg: iteration cap (0 = 100).
void BM_PerspectiveRefine(benchmark::State& state) {
  const PerspectiveScene scene = PerspectiveBenchScene();
  const int cap = state.range(0) > 0 ? static_cast<int>(state.range(0)) : 100;
  PerspectiveRefineReport rep;
  for (auto _ : state) {
    PerspectivePlanarSolution s = scene.truth;
    RefinePerspectivePlanarMotion(scene.problem, {}, cap, &s, &rep);
    benchmark::DoNotOptimize(s.angle.data());
  }
  if (!rep.success) state.SkipWithError(rep.message.c_str());
  state.counters["rms_before"] = rep.initial_rms_px;
  state.counters["rms_after"] = rep.final_rms_px;
  state.counters["iterations"] = rep.iterations;
  state.counters["ms_per_iteration"] = rep.time_ms / std::max(rep.iterations, 1);
}

// The whole perspective solve from nothing: undistortion, two affine closed forms, four starts, per-camera seed
// choice, bundle adjustment.
void BM_PerspectiveSolve(benchmark::State& state) {
  const PerspectiveScene scene = PerspectiveBenchScene();
  PerspectivePlanarSolution s;
  PerspectivePlanarSummary sum;
  for (auto _ : state) {
    SolvePerspectivePlanarMotion(scene.problem, {}, &s, &sum);
    benchmark::DoNotOptimize(s.angle.data());
  }
  if (!sum.IsOk()) state.SkipWithError(sum.message.c_str());
  state.counters["rms_px"] = sum.rms_px;
  state.counters["iterations"] = sum.iterations;
}

// One live window through the one pipeline (planar::SolvePlanarWindow with the service's real-time options and a
// warm start from the truth in another gauge, as the rig estimate is): range(0) = 1 perspective model
// (perspective_window.h), 0 the affine model on the affine bench window (baseline, same run).
void BM_LiveWindow(benchmark::State& state) {
  const bool perspective = state.range(0) == 1;
  PlanarPipelineOptions o = RealTimePipelineOptions();
  PlanarMotionProblem problem;
  PlanarGauge g;
  g.phi = 0.3;
  g.A_S = 1.1 * PlanarRotation(0.2);
  g.d_P = Eigen::Vector2d(0.1, -0.2);
  g.eps_k.assign(4, 1);
  g.beta_k.assign(4, 0.05);
  if (perspective) {
    const PerspectiveScene scene = PerspectiveBenchScene();
    problem = scene.problem.observations;
    o.camera_model = PlanarCameraModel::kPerspective;
    for (std::size_t k = 0; k < scene.problem.intrinsics.size(); ++k)
      o.intrinsics[problem.cameras[k].id] = scene.problem.intrinsics[k];
    PlanarMotionSolution initial = FromPerspectiveSolution(scene.truth, scene.problem.intrinsics);
    ApplyGauge(g, &initial);
    o.initial = initial;
  } else {
    const PlanarScene scene = BenchScene(60);
    problem = scene.problem;
    PlanarMotionSolution initial = scene.truth;
    ApplyGauge(g, &initial);
    o.initial = ToAxisFrame(initial);
  }
  o.Check();
  PlanarResult r;
  for (auto _ : state) {
    r = SolvePlanarWindow(problem, o);
    benchmark::DoNotOptimize(r.solution.angle.data());  // (DoNotOptimize(double&) clobbers the double: "+r")
  }
  if (!r.ok() || r.refined_from != PlanarRefinedFrom::kWarmStart) state.SkipWithError("not refined from the warm start");
  state.counters["rms_px"] = benchmark::Counter(r.rms_px);
  state.counters["iterations"] = benchmark::Counter(
      r.perspective_warm ? r.perspective_warm->iterations : (r.refinement ? r.refinement->iterations : 0));
}

// The table rig's start-up window whose affine starts all end at 9.75 px (docs/math.md §D.3); arg 1: with the
// tag-pose start (0.214 px), 0: without.
PerspectivePlanarProblem TableColdWindow() {
  const io::Observations obs = io::ReadObservations(std::string(RIGRECON_SOURCE_DIR) +
                                                    "/tests/data/planar/table_cold_window.json");
  PerspectivePlanarProblem p;
  p.observations = BuildPlanarProblem(obs).problem;
  p.tag_size = 0.2;
  const auto intrinsics = IntrinsicsOf(obs);
  for (const auto& c : p.observations.cameras) p.intrinsics.push_back(intrinsics.at(c.id));
  return p;
}

void BM_ColdWindow(benchmark::State& state) {
  const PerspectivePlanarProblem p = TableColdWindow();
  PerspectivePlanarOptions o;
  o.try_tag_start = state.range(0) == 1;
  PerspectivePlanarSolution s;
  PerspectivePlanarSummary sum;
  for (auto _ : state) {
    SolvePerspectivePlanarMotion(p, o, &s, &sum);
    benchmark::DoNotOptimize(s.angle.data());
  }
  state.counters["rms_px"] = sum.rms_px;
}

void BM_TagPoseStart(benchmark::State& state) {
  const PerspectivePlanarProblem p = TableColdWindow();
  PlanarMotionProblem normalised;
  std::string why;
  UndistortTracks(p, &normalised, &why);
  PerspectivePlanarSolution s;
  for (auto _ : state) {
    if (!TagPoseStart(normalised, p.tag_size, &s, &why)) state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(s.angle.data());
  }
}

BENCHMARK(BM_ColdWindow)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TagPoseStart)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PerspectiveRefine)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LiveWindow)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PerspectiveSolve)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ThinBdcsvdOfW)->Arg(60)->Arg(300)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedFormSolve)->Arg(60)->Arg(300)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ClosedFormSolveFullSvd)->Arg(60)->Arg(300)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Refine)->Args({60, 0})->Args({60, 10})->Args({300, 10})->Unit(benchmark::kMillisecond);

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void AccuracyTable() {
  std::printf("| camera | sigma px | closed RMS px | closed angle max rad | closed cam rel | closed pts rel | "
              "refined RMS px | refined angle max rad | refined cam rel | refined pts rel | closed OK |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (auto camera : {SceneCamera::kAffine, SceneCamera::kPerspective})
    for (double sigma : {0.0, 0.5, 1.0, 2.0}) {
      std::vector<double> v[8];
      int ok = 0;
      constexpr int kSeeds = 7;
      for (uint32_t seed = 1; seed <= kSeeds; ++seed) {
        PlanarSceneOptions o;
        o.num_cameras = 3;
        o.num_points_per_camera = 10;
        o.num_frames = 100;
        o.camera = camera;
        o.camera_distance = 100.0;
        o.noise_sigma_px = sigma;
        o.seed = seed;
        const PlanarScene scene = MakePlanarScene(o);
        PlanarMotionSolution sol;
        PlanarMotionSummary sum;
        ok += SolvePlanarMotion(scene.problem, {}, &sol, &sum) ? 1 : 0;
        if (!sum.has_solution) continue;
        PlanarErrors e = EvaluatePlanarSolution(sol, scene.truth);
        v[0].push_back(sum.rms_px);
        v[1].push_back(e.angle_max_rad);
        v[2].push_back(e.camera_rel);
        v[3].push_back(e.points_rel);
        PlanarRefineSummary rs;
        RefinePlanarMotion(scene.problem, {}, &sol, &rs);
        e = EvaluatePlanarSolution(sol, scene.truth);
        v[4].push_back(rs.final_rms_px);
        v[5].push_back(e.angle_max_rad);
        v[6].push_back(e.camera_rel);
        v[7].push_back(e.points_rel);
      }
      std::printf("| %s | %.1f |", camera == SceneCamera::kAffine ? "affine" : "perspective D=100", sigma);
      for (auto& x : v) std::printf(" %.3g |", Median(x));
      std::printf(" %d/%d |\n", ok, kSeeds);
    }
}

}  // namespace
}  // namespace rigrecon::planar

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--accuracy") == 0) {
      rigrecon::planar::AccuracyTable();
      return 0;
    }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
