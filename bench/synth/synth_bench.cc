// rigrecon-synth per-image costs on the default rig (640x480, 4 cameras at 20 m): rendering one frame (box
// over the cached background) against PNG-encoding it (the baseline: every image is written once), and the
// per-camera setup (background ray casting and ground tags).
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "synth/render.h"
#include "synth/scene.h"

namespace rigrecon::synth {
namespace {

const Scene& DefaultScene() {
  static const Scene scene = [] {
    cv::setNumThreads(1);
    return BuildScene(PresetOptions("default"));
  }();
  return scene;
}

void BM_RenderFrame(benchmark::State& state) {
  const Scene& scene = DefaultScene();
  CameraRenderer renderer(scene, 0);
  int f = 0;
  for (auto _ : state) {
    cv::Mat img = renderer.Render(scene.PoseAt(scene.ExposureUtime(0, f)).T_world_object());
    benchmark::DoNotOptimize(img.data);
    f = (f + 1) % scene.options.NumFrames();
  }
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);

void BM_EncodePng(benchmark::State& state) {
  const Scene& scene = DefaultScene();
  CameraRenderer renderer(scene, 0);
  const cv::Mat img = renderer.Render(scene.PoseAt(scene.ExposureUtime(0, 0)).T_world_object());
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, static_cast<int>(state.range(0)), cv::IMWRITE_PNG_STRATEGY,
                                   static_cast<int>(state.range(1))};
  std::vector<uchar> buf;
  for (auto _ : state) {
    cv::imencode(".png", img, buf, params);
    benchmark::DoNotOptimize(buf.data());
  }
  state.counters["bytes"] = static_cast<double>(buf.size());
}
BENCHMARK(BM_EncodePng)
    ->Args({1, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY})
    ->Args({1, cv::IMWRITE_PNG_STRATEGY_DEFAULT})
    ->Args({0, cv::IMWRITE_PNG_STRATEGY_DEFAULT})
    ->Unit(benchmark::kMillisecond);

void BM_CameraSetup(benchmark::State& state) {
  const Scene& scene = DefaultScene();
  for (auto _ : state) {
    CameraRenderer renderer(scene, 0);
    benchmark::DoNotOptimize(renderer.background().data);
  }
}
BENCHMARK(BM_CameraSetup)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rigrecon::synth

BENCHMARK_MAIN();
