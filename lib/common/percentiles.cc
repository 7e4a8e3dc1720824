#include "common/percentiles.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace rigrecon {

RecentSamples::RecentSamples(std::size_t capacity) : ring_(capacity) { RIGRECON_CHECK(capacity > 0); }

void RecentSamples::Add(double value) {
  ring_[next_] = value;
  next_ = (next_ + 1) % ring_.size();
  filled_ = std::min(filled_ + 1, ring_.size());
}

double NearestRankPercentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const double clamped = std::clamp(p, 0.0, 100.0);
  std::size_t rank = static_cast<std::size_t>(std::ceil(clamped / 100.0 * static_cast<double>(v.size())));
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank - 1), v.end());
  return v[rank - 1];
}

double RecentSamples::Percentile(double p) const {
  return NearestRankPercentile({ring_.begin(), ring_.begin() + static_cast<std::ptrdiff_t>(filled_)}, p);
}

void RecentSamples::Clear() {
  next_ = 0;
  filled_ = 0;
}

}  // namespace rigrecon
