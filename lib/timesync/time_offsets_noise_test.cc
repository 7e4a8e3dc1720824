// Clock offsets with pixel noise (docs/math.md §D.2), the acceptance set: sigma = 0.5 px, offsets uniform
// in +-60 ms, random sub-frame phases, 4 cameras, 30 fps, 10 s; one camera drops 10 % of its frames, one sees
// only 1 or 2 points, and in half of the seeds that camera is the reference. 20 seeds (fixed).
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "timesync/time_offsets.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {
namespace {

TEST(TimeOffsetsNoise, WithinBoundsAndHonestStd) {
  int within_4_std = 0, estimates = 0;
  double worst_full = 0.0, worst_small = 0.0;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> offset(-60'000.0, 60'000.0), phase(0.0, 1.0);
    SyncSceneOptions o;
    o.seed = seed;
    o.noise_sigma_px = 0.5;
    const int points[4] = {8, 8, 8, 1 + static_cast<int>(seed % 2)};
    for (int k = 0; k < 4; ++k) {
      SyncCameraSpec c;
      c.num_points = points[k];
      c.clock_offset_us = static_cast<int64_t>(offset(rng));
      c.phase_frames = phase(rng);
      if (k == 2) c.drop_fraction = 0.1;
      o.cameras.push_back(c);
    }
    if (seed % 4 >= 2) std::swap(o.cameras[0], o.cameras[3]);  // the 1- or 2-point camera is the reference
    const SyncScene scene = MakeSyncScene(o);
    TimeOffsetSummary s;
    ASSERT_TRUE(EstimateTimeOffsets(scene.problem, {}, &s)) << "seed " << seed << ": " << s.BriefReport();
    std::printf("seed %2u: %s\n", seed, s.BriefReport().c_str());
    EXPECT_EQ(s.cameras[0].offset_us, 0.0);
    EXPECT_EQ(s.cameras[0].std_us, 0.0);
    for (int k = 1; k < 4; ++k) {
      const double err = s.cameras[static_cast<std::size_t>(k)].offset_us - scene.true_offset_us[static_cast<std::size_t>(k)];
      const double sd = s.cameras[static_cast<std::size_t>(k)].std_us;
      ASSERT_TRUE(std::isfinite(sd) && sd > 0.0);
      // The offset of a camera relative to a 1- or 2-point camera is as uncertain as that camera's own.
      const bool small = o.cameras[static_cast<std::size_t>(k)].num_points <= 2 || o.cameras[0].num_points <= 2;
      EXPECT_LE(std::abs(err), small ? 2000.0 : 1000.0) << "seed " << seed << " camera " << k;
      (small ? worst_small : worst_full) = std::max(small ? worst_small : worst_full, std::abs(err));
      ++estimates;
      if (std::abs(err) <= 4.0 * sd) ++within_4_std;
    }
  }
  std::printf("worst error: %.0f us (>= 8-point cameras), %.0f us (involving a 1-2-point camera); "
              "%d of %d within 4 std\n", worst_full, worst_small, within_4_std, estimates);
  EXPECT_GE(within_4_std, (9 * estimates + 9) / 10);
}

}  // namespace
}  // namespace rigrecon::timesync
