#include "reconstruct/sliding_window.h"

#include <algorithm>

#include "common/check.h"

namespace rigrecon::reconstruct {

SlidingWindow::SlidingWindow(SlidingWindowOptions options) : options_(options) {
  RIGRECON_CHECK(options_.window >= 1 && options_.step >= 1 && options_.history >= options_.window);
}

bool SlidingWindow::Add(sync::SyncedFrame frame) {
  flat_.push_back(FlatPoints(frame));
  history_.push_back(std::move(frame));
  while (static_cast<int>(history_.size()) > options_.history) {
    history_.pop_front();
    flat_.pop_front();
  }
  ++since_window_;
  return static_cast<int>(history_.size()) >= options_.window && since_window_ >= options_.step;
}

bool SlidingWindow::Pending() const {
  return since_window_ > 0 && static_cast<int>(history_.size()) >= options_.window;
}

KeyframeSelection SlidingWindow::Take() {
  since_window_ = 0;
  return SelectKeyframes(flat_, options_.window, options_.keyframe_min_coverage);
}

int SlidingWindow::fill() const { return std::min(static_cast<int>(history_.size()), options_.window); }

}  // namespace rigrecon::reconstruct
