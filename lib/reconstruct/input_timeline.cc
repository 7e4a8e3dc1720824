#include "reconstruct/input_timeline.h"

#include <algorithm>

#include "common/check.h"

namespace rigrecon::reconstruct {

InputTimeline::InputTimeline(InputTimelineOptions options) : options_(options) {
  if (options_.restart_back_us <= 0) throw InputError("reconstruct: the restart threshold must be positive");
  if (options_.replay_min_lag_us < 0) throw InputError("reconstruct: replay_min_lag_us must be >= 0");
  if (options_.confirm_frames < 1) throw InputError("reconstruct: confirm_frames must be >= 1");
}

bool InputTimeline::Observe(int64_t utime, int64_t now) {
  bool restart = false;
  if (newest_ != 0 && utime < newest_ - options_.restart_back_us) {
    behind_newest_ = behind_ == 0 ? utime : std::max(behind_newest_, utime);
    if (++behind_ < options_.confirm_frames) return false;
    restart = true;
    ++restarts_;
    last_jump_us_ = newest_ - utime;
    newest_ = behind_newest_;
    have_lag_ = false;
  }
  behind_ = 0;
  newest_ = std::max(newest_, utime);
  const int64_t lag = now - utime;
  min_lag_ = have_lag_ ? std::min(min_lag_, lag) : lag;
  have_lag_ = true;
  return restart;
}

}  // namespace rigrecon::reconstruct
