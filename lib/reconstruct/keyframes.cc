#include "reconstruct/keyframes.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rigrecon::reconstruct {

KeyframeSelection SelectKeyframes(const std::deque<sync::SyncedFrame>& history, int count, double min_coverage) {
  KeyframeSelection sel;
  const int n = static_cast<int>(history.size());
  if (n == 0 || count <= 0) return sel;
  // Dense layout over the newest frame's observations: slot j = (camera, point) of the newest frame.
  const sync::SyncedFrame& newest = history.back();
  std::vector<std::pair<std::size_t, const std::string*>> slots;
  for (std::size_t k = 0; k < newest.points.size(); ++k) {
    for (const auto& [id, x] : newest.points[k]) slots.push_back({k, &id});
  }
  const int m = static_cast<int>(slots.size());
  // Cameras the candidates must see: those of the newest frame that are present in at least `count` history
  // frames (a camera that just came back is not required until it has enough frames to fill a window; the
  // window then simply drops it).
  std::vector<std::size_t> required;
  for (std::size_t k = 0; k < newest.points.size(); ++k) {
    if (newest.points[k].empty()) continue;
    int present = 0;
    for (const auto& f : history) present += f.points.size() > k && !f.points[k].empty() ? 1 : 0;
    if (present >= count) required.push_back(k);
  }
  std::vector<int> cand;      // history indices
  std::vector<double> value;  // cand.size() x 2m: (u, v) per slot, 0 where unseen
  std::vector<double> seen;   // cand.size() x 2m: 1 where seen
  // At most 3 * count candidates, evenly spaced in the history (the newest always included): the spread of a
  // farthest-point sample barely changes, the cost drops with the history length.
  const int stride = std::max(1, n / std::max(1, 3 * count));
  std::vector<double> v(2 * static_cast<std::size_t>(m)), w(2 * static_cast<std::size_t>(m));
  for (int i = (n - 1) % stride; i < n; i += stride) {
    const sync::SyncedFrame& f = history[static_cast<std::size_t>(i)];
    bool all_required = true;
    for (std::size_t k : required) all_required = all_required && f.points.size() > k && !f.points[k].empty();
    if (i != n - 1 && !all_required) continue;
    std::fill(v.begin(), v.end(), 0.0);
    std::fill(w.begin(), w.end(), 0.0);
    int hits = 0;
    // Slots are grouped by camera and sorted by id within a camera (map order): merge with the frame's map.
    std::size_t j = 0;
    while (j < slots.size()) {
      const std::size_t k = slots[j].first;
      if (k >= f.points.size()) break;
      auto it = f.points[k].begin();
      const auto end = f.points[k].end();
      for (; j < slots.size() && slots[j].first == k; ++j) {
        while (it != end && it->first < *slots[j].second) ++it;
        if (it == end || it->first != *slots[j].second) continue;
        ++hits;
        v[2 * j] = it->second.x();
        v[2 * j + 1] = it->second.y();
        w[2 * j] = w[2 * j + 1] = 1.0;
      }
    }
    if (i != n - 1 && (m == 0 || hits < min_coverage * m)) continue;
    cand.push_back(i);
    value.insert(value.end(), v.begin(), v.end());
    seen.insert(seen.end(), w.begin(), w.end());
  }
  sel.candidates = static_cast<int>(cand.size());
  const int c = static_cast<int>(cand.size());
  const std::size_t width = 2 * static_cast<std::size_t>(m);
  auto dist = [&](int a, int b) {
    const double* va = &value[static_cast<std::size_t>(a) * width];
    const double* vb = &value[static_cast<std::size_t>(b) * width];
    const double* wa = &seen[static_cast<std::size_t>(a) * width];
    const double* wb = &seen[static_cast<std::size_t>(b) * width];
    double s = 0, used = 0;
    for (std::size_t j = 0; j < width; ++j) {
      const double both = wa[j] * wb[j];
      const double d = va[j] - vb[j];
      s += both * d * d;
      used += both;
    }
    return used > 0 ? std::sqrt(2.0 * s / used) : 0.0;  // RMS over points (2 coordinates each)
  };
  std::vector<bool> chosen(static_cast<std::size_t>(c), false);
  std::vector<double> nearest(static_cast<std::size_t>(c), std::numeric_limits<double>::infinity());
  int pick = c - 1;  // the newest frame
  std::vector<int> picked;
  for (int round = 0; round < std::min(count, c); ++round) {
    chosen[static_cast<std::size_t>(pick)] = true;
    picked.push_back(pick);
    for (int i = 0; i < c; ++i) {
      if (!chosen[static_cast<std::size_t>(i)]) {
        nearest[static_cast<std::size_t>(i)] = std::min(nearest[static_cast<std::size_t>(i)], dist(i, pick));
      }
    }
    int best = -1;
    for (int i = c - 1; i >= 0; --i) {  // newest first: ties go to newer frames
      if (chosen[static_cast<std::size_t>(i)]) continue;
      if (best < 0 || nearest[static_cast<std::size_t>(i)] > nearest[static_cast<std::size_t>(best)]) best = i;
    }
    if (best < 0) break;
    if (round + 1 < std::min(count, c)) sel.min_spacing_px = nearest[static_cast<std::size_t>(best)];
    pick = best;
  }
  for (int p : picked) sel.indices.push_back(cand[static_cast<std::size_t>(p)]);
  std::sort(sel.indices.begin(), sel.indices.end());
  return sel;
}

}  // namespace rigrecon::reconstruct
