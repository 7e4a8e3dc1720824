// The sliding window of the reconstruction service (docs/architecture.md §1, stage 3): the history of
// synchronised frames, the step counter and the keyframe selection. This is where the sliding-window policy
// lives: keep the last `history` synchronised frames; once at least `window` (F) frames are held, a window is
// due every `step` (S) new frames; its F frames are keyframes chosen from the whole history to spread in image
// motion (keyframes.h, docs/math.md §C.1). Set from the rig YAML reconstruct.{window, step, keyframe_history,
// keyframe_min_coverage} (docs/formats.md).
#pragma once

#include <deque>

#include "reconstruct/keyframes.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

struct SlidingWindowOptions {
  int window = 60;                     // F: keyframes per window (>= 14, docs/math.md §A.2)
  int step = 10;                       // S: a window is due every S synchronised frames (>= 1)
  int history = 600;                   // synchronised frames kept for keyframe selection (>= window)
  double keyframe_min_coverage = 0.8;  // keyframes.h, in [0, 1]
};

class SlidingWindow {
 public:
  explicit SlidingWindow(SlidingWindowOptions options);  // CHECKs the bounds above (config::Check validates them)

  // Appends a synchronised frame (the oldest beyond `history` is dropped). Returns true when a window is due:
  // at least F frames are held and S frames arrived since the last window. Then call Take().
  bool Add(sync::SyncedFrame frame);
  // Frames arrived since the last window and a full window is held (what the end of input still solves).
  bool Pending() const;
  // The keyframes of the window to solve now (indices into history()); restarts the step count.
  KeyframeSelection Take();

  const std::deque<sync::SyncedFrame>& history() const { return history_; }
  const sync::SyncedFrame& newest() const { return history_.back(); }  // requires !empty()
  bool empty() const { return history_.empty(); }
  int fill() const;  // frames towards the next window: min(held, F)
  const SlidingWindowOptions& options() const { return options_; }

 private:
  SlidingWindowOptions options_;
  std::deque<sync::SyncedFrame> history_;
  std::deque<KeyframePoints> flat_;  // history_'s frames in the keyframe selection's layout (keyframes.h), in step
  int since_window_ = 0;
};

}  // namespace rigrecon::reconstruct
