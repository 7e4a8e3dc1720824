// The renderer's per-camera exposure times (lib/synth: sub-frame phases, clock offsets, frame-rate mismatch)
// against the clock-offset estimator: the offsets in groundtruth.json are recovered from observations.json
// (docs/formats.md: camera k stamps an exposure at world time T as T + clock_offset_us[k]).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "common/check.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"
#include "timesync/synchronise.h"

namespace rigrecon::synth {
namespace {

TEST(SynthTiming, OwnExposureTimesPerCamera) {
  SynthOptions o = PresetOptions("default");
  o.duration_s = 2;
  o.camera_fps = {30, 25, 30.5, 30};
  o.exposure_phase_jitter = 1.0;
  o.clock_offsets_us = {1000, -42'000, 17'000, 49'000};
  const Scene scene = BuildScene(o);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(scene.cameras[static_cast<std::size_t>(k)].fps, o.camera_fps[static_cast<std::size_t>(k)]);
    const double period = (scene.ExposureUtime(k, 20) - scene.ExposureUtime(k, 0)) / 20.0;
    EXPECT_NEAR(period, 1e6 / o.camera_fps[static_cast<std::size_t>(k)], 1.0);
  }
  const io::Observations obs = MakeObservations(scene, DropPattern(scene));
  for (const auto& f : obs.frames) {
    int k = 0;
    while (scene.cameras[static_cast<std::size_t>(k)].id != f.camera) ++k;
    const int64_t exposure = f.utime - scene.cameras[static_cast<std::size_t>(k)].clock_offset_us;
    const int64_t frame0 = scene.ExposureUtime(k, 0);
    const double frames = (exposure - frame0) * o.camera_fps[static_cast<std::size_t>(k)] * 1e-6;
    EXPECT_NEAR(frames, std::round(frames), 1e-3) << f.camera << " " << f.utime;
  }
  SynthOptions bad = o;
  bad.camera_fps = {30, 25};
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(SynthTiming, RenderedOffsetsRecovered) {
  SynthOptions o = PresetOptions("default");
  o.duration_s = 10;
  o.exposure_phase_jitter = 1.0;
  o.random_clock_offset_us = 50'000;
  o.seed = 5;
  const Scene scene = BuildScene(o);
  const io::Observations obs = MakeObservations(scene, DropPattern(scene));
  timesync::TimeOffsetSummary s;
  io::Observations synced;
  const bool ok = timesync::EstimateAndSynchronise(obs, {}, &s, &synced);
  std::printf("%s\n", s.BriefReport().c_str());
  ASSERT_TRUE(ok) << s.message;
  for (std::size_t k = 0; k < 4; ++k) {
    const double truth = static_cast<double>(scene.cameras[k].clock_offset_us - scene.cameras[0].clock_offset_us);
    std::printf("  %s: true %+.1f us, estimated %+.1f +- %.1f us\n", scene.cameras[k].id.c_str(), truth,
                s.cameras[k].offset_us, s.cameras[k].std_us);
    // Perspective cameras at 20 m seen through the affine 5-D model (docs/math.md §C.2): a small model error.
    EXPECT_NEAR(s.cameras[k].offset_us, truth, 1000.0) << k;
  }
}

}  // namespace
}  // namespace rigrecon::synth
