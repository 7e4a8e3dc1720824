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
  std::vector<int> cand;  // history indices
  std::vector<double> value;  // cand.size() x 2m (u, v; NaN = unseen)
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < n; ++i) {
    const sync::SyncedFrame& f = history[static_cast<std::size_t>(i)];
    bool all_required = true;
    for (std::size_t k : required) all_required = all_required && f.points.size() > k && !f.points[k].empty();
    if (i != n - 1 && !all_required) continue;
    int seen = 0;
    std::vector<double> v(2 * static_cast<std::size_t>(m), nan);
    for (int j = 0; j < m; ++j) {
      const auto& pts = f.points[slots[static_cast<std::size_t>(j)].first];
      auto it = pts.find(*slots[static_cast<std::size_t>(j)].second);
      if (it == pts.end()) continue;
      ++seen;
      v[2 * static_cast<std::size_t>(j)] = it->second.x();
      v[2 * static_cast<std::size_t>(j) + 1] = it->second.y();
    }
    if (i != n - 1 && (m == 0 || seen < min_coverage * m)) continue;
    cand.push_back(i);
    value.insert(value.end(), v.begin(), v.end());
  }
  sel.candidates = static_cast<int>(cand.size());
  const int c = static_cast<int>(cand.size());
  auto dist = [&](int a, int b) {
    const double* va = &value[static_cast<std::size_t>(a) * 2 * static_cast<std::size_t>(m)];
    const double* vb = &value[static_cast<std::size_t>(b) * 2 * static_cast<std::size_t>(m)];
    double s = 0;
    int used = 0;
    for (int j = 0; j < 2 * m; j += 2) {
      if (std::isnan(va[j]) || std::isnan(vb[j])) continue;
      const double du = va[j] - vb[j], dv = va[j + 1] - vb[j + 1];
      s += du * du + dv * dv;
      ++used;
    }
    return used > 0 ? std::sqrt(s / used) : 0.0;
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
