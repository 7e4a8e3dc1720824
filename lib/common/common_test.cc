#include <gtest/gtest.h>

#include "common/check.h"
#include "common/percentiles.h"
#include "common/time.h"

namespace rigrecon {
namespace {

TEST(RecentSamples, NearestRankPercentiles) {
  RecentSamples s(4);
  EXPECT_EQ(s.Percentile(50), 0.0);
  for (double v : {5.0, 1.0, 3.0, 2.0, 4.0}) s.Add(v);  // 5 falls out of the ring
  EXPECT_EQ(s.size(), 4u);
  EXPECT_EQ(s.Percentile(0), 1.0);
  EXPECT_EQ(s.Percentile(50), 2.0);
  EXPECT_EQ(s.Percentile(100), 4.0);
}

TEST(NearestRankPercentile, OfAVector) {
  EXPECT_EQ(NearestRankPercentile({}, 99), 0.0);
  std::vector<double> v;
  for (int i = 174; i >= 1; --i) v.push_back(i);  // 1..174, descending
  EXPECT_EQ(NearestRankPercentile(v, 99), 173.0);  // ceil(0.99 * 174) = 173rd: the second-slowest
  EXPECT_EQ(NearestRankPercentile(v, 50), 87.0);
  EXPECT_EQ(NearestRankPercentile(v, 0), 1.0);
  EXPECT_EQ(NearestRankPercentile(v, 100), 174.0);
}

TEST(Time, ClocksAdvance) {
  const int64_t a = MonotonicUtime();
  const int64_t b = MonotonicUtime();
  EXPECT_LE(a, b);
  EXPECT_GT(NowUtime(), 1600000000LL * 1000000);
}

TEST(CheckDeathTest, AbortsWithMessage) {
  EXPECT_DEATH({ RIGRECON_CHECK(1 + 1 == 3) << "arithmetic"; }, "CHECK failed.*arithmetic");
}

}  // namespace
}  // namespace rigrecon
