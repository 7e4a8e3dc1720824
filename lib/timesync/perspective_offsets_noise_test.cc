// Clock offsets refined in the perspective model with noise (docs/math.md §D.5): sigma = 0.5 px, offsets uniform
// in +-60 ms, random phases, 4 cameras x 8 points, 30 fps, 10 s, 20 seeds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "timesync/perspective_offsets.h"
#include "timesync/perspective_offsets_testing.h"

namespace rigrecon::timesync {
namespace {

// sigma = 0.5 px, offsets uniform in +-60 ms, random phases, 8 points per camera: every error <= 1 ms and within
// 4 reported std in >= 90 % of the estimates.
TEST(PerspectiveOffsets, NoiseAccuracyAndHonestStd) {
  int within = 0, total = 0;
  double worst = 0.0;
  std::vector<double> ratios;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed * 101u);
    std::uniform_int_distribution<int64_t> offset(-60'000, 60'000);
    std::uniform_real_distribution<double> phase(0.0, 1.0);
    PerspectiveSyncSceneOptions o = TableRig({offset(rng), offset(rng), offset(rng), offset(rng)},
                                             {phase(rng), phase(rng), phase(rng), phase(rng)}, seed, 0.5);
    o.duration_s = 10.0;
    const PerspectiveSyncScene scene = MakePerspectiveSyncScene(o);
    PerspectiveOffsetOptions po;
    po.Check();
    PerspectiveOffsetSummary s;
    io::Observations sync;
    const bool ok = EstimatePerspectiveOffsets(scene.observations, po, SolveOptions(scene), &s, &sync);
    std::printf("seed %u: %s\n  truth %+.1f %+.1f %+.1f; start %s\n", seed, s.BriefReport().c_str(),
                scene.true_offset_us[1], scene.true_offset_us[2], scene.true_offset_us[3], s.start.BriefReport().c_str());
    ASSERT_TRUE(ok) << s.BriefReport() << "\n  start: " << s.start.BriefReport();
    for (std::size_t k = 1; k < 4; ++k) {
      const double err = s.offsets.cameras[k].offset_us - scene.true_offset_us[k];
      worst = std::max(worst, std::abs(err));
      EXPECT_LE(std::abs(err), 1000.0) << "seed " << seed << " camera " << k;
      ratios.push_back(std::abs(err) / s.offsets.cameras[k].std_us);
      within += std::abs(err) <= 4.0 * s.offsets.cameras[k].std_us ? 1 : 0;
      ++total;
    }
  }
  std::sort(ratios.begin(), ratios.end());
  std::printf("worst error %.1f us; %d of %d within 4 std; |error|/std median %.2f, 90th %.2f\n", worst, within, total,
              ratios[ratios.size() / 2], ratios[ratios.size() * 9 / 10]);
  EXPECT_GE(within, static_cast<int>(std::ceil(0.9 * total)));
}

}  // namespace
}  // namespace rigrecon::timesync
