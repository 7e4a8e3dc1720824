// Keyframe selection for the sliding window (docs/math.md §C.1): a window of F consecutive frames of smooth motion
// barely spans the 5-D motion subspace and the closed form then degrades badly (trig conditioning ~1e-3), so
// the window's frames are chosen from a longer history to spread in image motion, which for a rigid object on
// a plane means spread in rotation and translation.
//
// Method: farthest-point sampling in observation space. The newest frame is always a keyframe (the window
// must be current). Candidates are history frames that see every camera of the newest frame (that has at least
// `count` frames in the history) and at least `min_coverage` of the newest frame's
// (camera, point) observations, so that few points are dropped by the "seen in every window frame" rule. The
// distance of two frames is the RMS image displacement over the newest frame's observations both see (px).
// Greedy: repeatedly add the candidate whose distance to the nearest chosen keyframe is largest (ties: the
// newer frame). At most 3 F candidates, evenly spaced in the history. O(F^2 x points). Returns indices into `history`, ascending (= ascending time).
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

struct KeyframeSelection {
  std::vector<int> indices;   // into history, ascending
  double min_spacing_px = 0;  // distance of the last keyframe added to its nearest neighbour (spread quality)
  int candidates = 0;
};

// A synchronised frame's observations in the layout the selection reads: per camera, the points sorted by a
// 64-bit hash of their id (FNV-1a; two ids of one camera colliding would only count as one point here), pixels in
// single precision. SlidingWindow builds it once per frame, so a window's candidate scan reads contiguous memory:
// walking the std::map nodes of ~200 candidate frames, cache-cold in the service, was most of the selection's
// time there (bench/RESULTS.md session 20).
struct KeyframePoints {
  struct Point {
    uint64_t key;  // hash of the point id
    float u, v;    // px
  };
  std::vector<std::vector<Point>> cameras;  // SyncedFrame::points order
};
KeyframePoints FlatPoints(const sync::SyncedFrame& frame);

KeyframeSelection SelectKeyframes(const std::deque<KeyframePoints>& history, int count, double min_coverage);
// The same on the frames themselves (flattens each first; tests and tools).
KeyframeSelection SelectKeyframes(const std::deque<sync::SyncedFrame>& history, int count, double min_coverage);

}  // namespace rigrecon::reconstruct
