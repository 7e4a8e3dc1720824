// A bounded window of recent samples (e.g. detection times) and its percentiles, for status messages.
#pragma once

#include <cstddef>
#include <vector>

namespace rigrecon {

// Nearest-rank percentile p in [0, 100] of `values` (taken by value: partially reordered); 0 when empty.
double NearestRankPercentile(std::vector<double> values, double p);

class RecentSamples {
 public:
  explicit RecentSamples(std::size_t capacity = 256);
  void Add(double value);
  // Nearest-rank percentile p in [0, 100] of the samples held; 0 when empty.
  double Percentile(double p) const;
  std::size_t size() const { return filled_; }
  void Clear();

 private:
  std::vector<double> ring_;
  std::size_t next_ = 0;
  std::size_t filled_ = 0;
};

}  // namespace rigrecon
