// Band-structured visibility (each point seen by 5 consecutive views, the paper's Figs 13 / 17), noise 0.5 px:
//   Peak RSS is that of the whole process (scene generation included): run one benchmark per process.
//   BM_Solve/<path>/<m>/<n>/<c>: the whole SolveRefPlane (visibility check, one unit-ray solve, re-weighting,
//     with c = 1 the noise-aware status's Jacobian factorisation, docs/math.md B.11), near-plane search off. Counters: observations, peak RSS (MB, of the process: run one size per process,
//     --benchmark_filter), RMS.
//   BM_NullSpace/<path>/<m>/<n>: one null-space solve of the assembled unit-ray S only.
// Command (bench/RESULTS.md): build/bench/refplane_sparse_benchmark --benchmark_filter=<name> --benchmark_repetitions=3
#include <sys/resource.h>

#include <limits>

#include <benchmark/benchmark.h>
#include <Eigen/Dense>

#include "refplane/refplane_geometry.h"
#include "refplane/refplane_null_space.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_scene.h"

namespace rr = rigrecon::refplane;

namespace {

rr::Scene Band(int m, int n) {
  rr::RandomSceneOptions so;
  so.num_views = m;
  so.num_points = n;
  so.visibility = rr::Visibility::kBand;
  so.band_width = 5;
  so.noise_px = 0.5;
  so.seed = 7;
  return rr::RandomScene(so);
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

void BM_Solve(benchmark::State& state) {
  const rr::SolverPath path = state.range(0) == 0 ? rr::SolverPath::kDense : rr::SolverPath::kSparse;
  const rr::Scene s = Band(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  rr::RefPlaneOptions o;
  o.path = path;
  o.near_plane = rr::NearPlaneMode::kNone;
  // Long bands are near-critical by nature (a chain of 5-view links bends cheaply: sigma5/sigma4 = 2.2 at
  // 70 x 400, 1.05 at 200 x 2000 with 0.5 px): report the timing whatever the status.
  o.max_predicted_error = std::numeric_limits<double>::infinity();
  // 4th argument: the noise-aware status's Jacobian factorisation (docs/math.md B.11) on (1) or off (0), the
  // same-run baseline of its cost.
  o.predict_error = state.range(3) != 0;
  rr::RefPlaneSolver solver(o);
  rr::RefPlaneResult r;
  for (auto _ : state) {
    r = solver.Solve(s.views, s.reference);
    benchmark::DoNotOptimize(r.rms_px);
  }
  if (r.views.empty()) state.SkipWithError(r.message.c_str());
  state.counters["observations"] = r.num_observations_used;
  state.counters["rms_px"] = r.rms_px;
  state.counters["sv_ratio"] = r.singular_value_ratio;
  state.counters["predicted_error"] = r.predicted_error;
  state.counters["conditioning_ms"] = r.timings.conditioning_ms;
  state.counters["inverse_iterations"] = r.sparse_iterations;
  state.counters["converged"] = r.message.find("did not converge") == std::string::npos ? 1 : 0;
  state.counters["reweights"] = r.reweight_iterations;
  state.counters["peak_rss_MB"] = PeakRssMb();
}

void BM_NullSpace(benchmark::State& state) {
  const bool dense = state.range(0) == 0;
  const rr::Scene s = Band(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  // Assemble the unit-ray S as the solver does (B.1, B.2).
  std::map<std::string, int> index;
  rr::internal::NullSpaceProblem p;
  p.num_views = static_cast<int>(s.views.size());
  for (size_t j = 0; j < s.views.size(); ++j) {
    std::array<Eigen::Vector2d, 4> x;
    for (int k = 0; k < 4; ++k) x[k] = s.views[j].points.at(s.reference[k]);
    const Eigen::Matrix3d hinv = rr::BasisHomography(x)->inverse();
    for (const auto& [id, px] : s.views[j].points) {
      if (id.rfind("ref:", 0) == 0) continue;
      const int i = index.emplace(id, static_cast<int>(index.size())).first->second;
      p.blocks.push_back({i, static_cast<int>(j), rr::RayComplementRows((hinv * px.homogeneous()).normalized())});
    }
  }
  p.num_points = static_cast<int>(index.size());
  rr::internal::SparseNullSpaceSolver sparse;
  double sv = 0;
  for (auto _ : state) {
    const rr::internal::NullSpaceSolution ns = dense ? rr::internal::DenseNullSpace(p) : sparse.Solve(p, 300, 1e-14);
    sv = ns.smallest_singular_values.size() > 4 ? ns.smallest_singular_values[4] / ns.smallest_singular_values[3] : 0;
    benchmark::DoNotOptimize(sv);
  }
  state.counters["observations"] = static_cast<double>(p.blocks.size());
  state.counters["unknowns"] = p.num_unknowns();
  state.counters["sv_ratio"] = sv;
  state.counters["peak_rss_MB"] = PeakRssMb();
}

}  // namespace

// path: 0 dense, 1 sparse; views; points.
// BM_Solve: path; views; points; conditioning (B.11) off / on.
BENCHMARK(BM_Solve)->ArgsProduct({{0}, {35}, {129}, {0, 1}})->ArgsProduct({{1}, {35}, {129}, {0, 1}})
    ->ArgsProduct({{0}, {70}, {400}, {0, 1}})->ArgsProduct({{1}, {70}, {400}, {0, 1}})
    ->ArgsProduct({{1}, {200}, {2000}, {0, 1}})->ArgsProduct({{1}, {2000}, {20000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_NullSpace)->Args({0, 35, 129})->Args({1, 35, 129})->Args({0, 70, 400})->Args({1, 70, 400})
    ->Args({1, 200, 2000})->Args({1, 2000, 20000})->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
