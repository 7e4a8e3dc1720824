// The timeline of the tag frames a live service receives (docs/deploy.md, "Replaying a log into a live
// service"): a log played into the service (tools/rigrecon-replay) carries the exposure times of the day it was
// recorded, and playing it again sends the same times once more.
//   - restart: `confirm_frames` frames in a row older than the newest one seen by more than `restart_back_us`
//     (the service: one window) start a new timeline; the service then starts a new reconstruction instead of
//     rejecting every frame of the second play as time_backwards. A small out-of-order delay stays a validator
//     matter, and a single stray old frame (or a forged one: LCM has no authentication) does not reset the rig;
//     the service only shows it frames its validator rejected as time_backwards, never malformed ones;
//   - replayed clock: when frames arrive much later than their exposure time (more than `replay_min_lag_us`),
//     they are a replay and "now on the frames' clock" is now - clock_offset_us(), the smallest arrival lag seen
//     on this timeline; the service measures its latency against that clock, not against today's date.
// Pure bookkeeping on µs values: no clock of its own, no locking (the service's loop thread calls it).
#pragma once

#include <cstdint>

namespace rigrecon::reconstruct {

struct InputTimelineOptions {
  int64_t restart_back_us = 0;                // µs; > 0 (the service: window frames x sync period)
  int64_t replay_min_lag_us = 5'000'000;      // µs: a smaller arrival lag is a live camera (clock skew, queues)
  int confirm_frames = 5;                     // consecutive old frames that make a restart
};

class InputTimeline {
 public:
  explicit InputTimeline(InputTimelineOptions options);

  // A frame with exposure time `utime` arrives at service time `now` (µs). Returns true when it confirms a new
  // timeline (the caller starts over); the frame then belongs to the new timeline. Frames still unconfirmed
  // change nothing else.
  bool Observe(int64_t utime, int64_t now);

  int64_t newest_utime() const { return newest_; }        // µs, 0 before the first frame
  int64_t last_jump_us() const { return last_jump_us_; }  // µs: how far back the last restart went
  int restarts() const { return restarts_; }
  // µs to subtract from the service clock to get the frames' clock: 0 for live frames.
  int64_t clock_offset_us() const { return min_lag_ > options_.replay_min_lag_us ? min_lag_ : 0; }

 private:
  InputTimelineOptions options_;
  int64_t newest_ = 0;
  int64_t min_lag_ = 0;
  bool have_lag_ = false;
  int64_t last_jump_us_ = 0;
  int restarts_ = 0;
  int behind_ = 0;               // consecutive frames older than the threshold
  int64_t behind_newest_ = 0;    // the newest of them
};

}  // namespace rigrecon::reconstruct
