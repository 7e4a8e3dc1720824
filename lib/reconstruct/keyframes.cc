#include "reconstruct/keyframes.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace rigrecon::reconstruct {

namespace {

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 14695981039346656037ull;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

KeyframePoints FlatPoints(const sync::SyncedFrame& frame) {
  KeyframePoints out;
  out.cameras.resize(frame.points.size());
  for (std::size_t k = 0; k < frame.points.size(); ++k) {
    auto& cam = out.cameras[k];
    cam.reserve(frame.points[k].size());
    for (const auto& [id, x] : frame.points[k])
      cam.push_back({Fnv1a(id), static_cast<float>(x.x()), static_cast<float>(x.y())});
    std::sort(cam.begin(), cam.end(), [](const auto& a, const auto& b) { return a.key < b.key; });
  }
  return out;
}

KeyframeSelection SelectKeyframes(const std::deque<sync::SyncedFrame>& history, int count, double min_coverage) {
  std::deque<KeyframePoints> flat;
  for (const sync::SyncedFrame& f : history) flat.push_back(FlatPoints(f));
  return SelectKeyframes(flat, count, min_coverage);
}

KeyframeSelection SelectKeyframes(const std::deque<KeyframePoints>& history, int count, double min_coverage) {
  KeyframeSelection sel;
  const int n = static_cast<int>(history.size());
  if (n == 0 || count <= 0) return sel;
  // Dense layout over the newest frame's observations: slot j = (camera, point) of the newest frame.
  const KeyframePoints& newest = history.back();
  struct Slot {
    std::size_t camera;  // index into KeyframePoints::cameras
    uint64_t key;        // point id hash
    float u, v;          // the newest frame's pixel: values are stored relative to it
  };
  std::vector<Slot> slots;
  for (std::size_t k = 0; k < newest.cameras.size(); ++k) {
    for (const KeyframePoints::Point& p : newest.cameras[k]) slots.push_back({k, p.key, p.u, p.v});
  }
  const int m = static_cast<int>(slots.size());
  // Cameras the candidates must see: those of the newest frame that are present in at least `count` history
  // frames (a camera that just came back is not required until it has enough frames to fill a window; the
  // window then simply drops it).
  std::vector<std::size_t> required;
  for (std::size_t k = 0; k < newest.cameras.size(); ++k) {
    if (newest.cameras[k].empty()) continue;
    int present = 0;
    for (const auto& f : history) present += f.cameras.size() > k && !f.cameras[k].empty() ? 1 : 0;
    if (present >= count) required.push_back(k);
  }
  std::vector<int> cand;      // history indices
  std::vector<float> value;  // cand.size() x 2m: (u, v) per slot minus the newest frame's, 0 where unseen
  std::vector<float> seen;   // cand.size() x 2m: 1 where seen
  // At most 3 * count candidates, evenly spaced in the history (the newest always included): the spread of a
  // farthest-point sample barely changes, the cost drops with the history length.
  const int stride = std::max(1, n / std::max(1, 3 * count));
  std::vector<float> v(2 * static_cast<std::size_t>(m)), w(2 * static_cast<std::size_t>(m));
  for (int i = (n - 1) % stride; i < n; i += stride) {
    const KeyframePoints& f = history[static_cast<std::size_t>(i)];
    bool all_required = true;
    for (std::size_t k : required) all_required = all_required && f.cameras.size() > k && !f.cameras[k].empty();
    if (i != n - 1 && !all_required) continue;
    std::fill(v.begin(), v.end(), 0.0f);
    std::fill(w.begin(), w.end(), 0.0f);
    int hits = 0;
    // Slots are grouped by camera and sorted by key within a camera, as the frame's points: merge.
    std::size_t j = 0;
    while (j < slots.size()) {
      const std::size_t k = slots[j].camera;
      if (k >= f.cameras.size()) break;
      auto it = f.cameras[k].begin();
      const auto end = f.cameras[k].end();
      for (; j < slots.size() && slots[j].camera == k; ++j) {
        while (it != end && it->key < slots[j].key) ++it;
        if (it == end || it->key != slots[j].key) continue;
        ++hits;
        v[2 * j] = it->u - slots[j].u;
        v[2 * j + 1] = it->v - slots[j].v;
        w[2 * j] = w[2 * j + 1] = 1.0f;
      }
    }
    if (i != n - 1 && (m == 0 || hits < min_coverage * m)) continue;
    cand.push_back(i);
    value.insert(value.end(), v.begin(), v.end());
    seen.insert(seen.end(), w.begin(), w.end());
  }
  sel.candidates = static_cast<int>(cand.size());
  const int c = static_cast<int>(cand.size());
  const auto width = static_cast<Eigen::Index>(2 * static_cast<std::size_t>(m));
  // One column per candidate (2m x c, column-major), reduced with Eigen's packet sums instead of a scalar loop
  // whose sum the compiler may not reorder, in single precision (pixels relative to the newest frame's: ~1e-4 px
  // resolution at worst; the sampling only compares distances). Farthest-point sampling evaluates c distances
  // per round, F rounds: this loop was most of the window's keyframe selection on the service's main thread
  // (bench/reconstruct/window_prep_bench.cc, bench/RESULTS.md session 20).
  const Eigen::Map<const Eigen::ArrayXXf> V(value.data(), width, c);
  const Eigen::Map<const Eigen::ArrayXXf> S(seen.data(), width, c);
  auto dist = [&](int a, int b) {
    const auto both = S.col(a) * S.col(b);
    const double used = both.sum();
    const double s = (both * (V.col(a) - V.col(b)).square()).sum();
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
