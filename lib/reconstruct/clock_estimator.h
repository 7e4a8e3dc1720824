// Live estimation of the cameras' clock offsets in the reconstruction service (docs/math.md §D.4,
// docs/architecture.md §1 "clock"): the service starts from the configured clock_offset_us and refines them
// from the tracks alone with the batch estimator (lib/timesync, docs/math.md §D.2).
//
// Data: per camera the raw tag frames it received (estimates use the object points only: static points carry no
// timing), on its own clock, over the last `history_us`: the estimator must see raw samples at their own times, not the
// synchroniser's interpolated grid (§D.2 "the trap"). An estimate's problem puts every sample on the rig clock
// with the offsets in use (camera_utime - c_k), so the estimated d_k are corrections: c_k <- c_k + d_k. The
// reference of an estimate is the first camera (configuration order) with data; its offset defines the rig
// clock and is never changed by an estimate.
//
// Schedule: an estimate is due every `period_us` of message time (deterministic in replay), every
// `verified_period_us` once an estimate has been applied or confirmed and no camera is in "jump"; Prepare (loop
// thread) copies the problem, Execute (the SolveQueue's clock lane: never the window solves' thread) runs the
// estimator, Complete (loop thread) decides:
//   - not OK (degenerate motion, bound reached, ...): reported (state unobservable / failed), not applied;
//   - OK but some camera's std >= apply_max_std_us: reported (uncertain), not applied;
//   - OK, every std below and some |d_k| > max(apply_min_change_us, 2 std_k): applied (the synchroniser re-stamps the
//     camera's frames); |d_k| >= restart_min_change_us also restarts the reconstruction, since the window history
//     and the rig estimate were built on clocks that far off (the service re-synchronises the frames held here,
//     History(), so the new history is not empty);
//   - otherwise the offsets in use are confirmed (their std becomes the new estimate's).
// Clock jumps: per camera the median frame interval per seq step; a frame whose interval differs from
// (seq step x median) by more than jump_threshold_us (at most 10 seq steps) is a clock step: the camera's
// offset moves provisionally by the difference at once (Observe's return value), its older samples are dropped
// and it is re-estimated from the new ones. A seq that goes back (daemon restart) also drops the older samples
// (the clock may have changed) without a provisional step. An estimate prepared before a jump is discarded.
//
// With intrinsics for every camera the estimate is made in the perspective model instead, from the raw tracks or
// against the service's motion (clock_perspective.h, docs/math.md §D.5).
// Pure bookkeeping plus the estimator call; no clock of its own, no locking (the loop thread calls everything
// except Execute, which touches only the job).
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/percentiles.h"
#include "config/rig_config.h"
#include "reconstruct/clock_perspective.h"
#include "reconstruct/messages.h"
#include "sync/frame_synchronizer.h"
#include "timesync/time_offsets.h"

namespace rigrecon::reconstruct {

// What the status reports per camera (configuration order).
struct ClockCameraState {
  std::string id;
  int64_t offset_us = 0;          // in use: camera clock minus rig clock (starts at the configured value)
  double offset_std_us = -1;      // 1-sigma of the estimate it comes from; 0: the reference; -1: configured
  double estimate_us = 0;         // latest estimate (applied or not), same convention; valid if estimate_std_us >= 0
  double estimate_std_us = -1;    // -1: no estimate yet (or no finite std)
  std::string state = "configured";  // configured | reference | estimated | jump
  int64_t jumps = 0;              // clock jumps / restarts detected
};

// One estimate in flight.
struct ClockJob {
  timesync::TimeOffsetProblem problem;     // samples on the rig clock of the offsets in use
  std::vector<int> cameras;                // problem camera -> camera index
  std::vector<int64_t> offsets_us;         // the offsets in use at Prepare, per problem camera
  std::vector<int64_t> generation;         // per problem camera at Prepare (a jump increments it)
  timesync::TimeOffsetOptions options;
  timesync::TimeOffsetSummary summary;     // filled by Execute
  // Set (AttachPerspectiveMotion) when the cameras have intrinsics and the service has a perspective rig estimate:
  // Execute then refines the estimate in the perspective model (clock_perspective.h, docs/math.md §D.5).
  std::optional<ClockPerspectiveInput> perspective;
  // Set (AttachTracksStart) instead, before any estimate was applied or confirmed on a calibrated rig: Execute then
  // estimates from the raw tracks alone (clock_perspective.h "live start", docs/math.md §D.5).
  std::optional<ClockTracksInput> from_tracks;
  double execute_ms = 0;                   // wall clock
  double execute_cpu_ms = 0;               // CPU clock of the thread that ran it
};

// What Complete asks the service to do.
struct ClockDecision {
  std::vector<std::pair<int, int64_t>> new_offsets;  // camera index -> new offset (µs)
  bool restart = false;                               // restart the reconstruction (history, rig estimate)
  std::string note;                                   // one line for the log ("" = nothing happened)
};

class ClockEstimator {
 public:
  // `offsets_us`: the configured clock_offset_us per camera; `object_tags`: the tags whose points are tracked.
  // `cfg` must have passed Check().
  ClockEstimator(const config::ClockEstimationConfig& cfg, std::vector<std::string> camera_ids,
                 const std::vector<int64_t>& offsets_us, std::set<int> object_tags);

  // A frame of camera `k` (its clock). Returns the camera's new offset when it shows a clock jump with a
  // measurable step (the caller moves the synchroniser's offset to it).
  std::optional<int64_t> Observe(int k, int64_t camera_utime, int64_t seq, const sync::PointMap& points);
  // An estimate is due (enabled, none in flight, period elapsed on the newest rig time seen).
  bool Due() const;
  // The next estimate's problem; nullptr (and the next one scheduled) when fewer than 2 cameras have enough
  // samples. Marks an estimate in flight until Complete.
  std::shared_ptr<ClockJob> Prepare();
  // Runs the estimator (any thread; touches only the job).
  static void Execute(ClockJob* job);
  // Loop thread: updates the states and returns what to apply.
  ClockDecision Complete(const ClockJob& job, bool deterministic);
  // The frames held (every camera since its last jump, at most history_us), in rig-time order with the offsets in
  // use: what the service re-synchronises when new offsets restart the reconstruction. Valid until the next call.
  struct RawFrame {
    int camera = 0;
    int64_t camera_utime = 0, seq = 0;
    const sync::PointMap* points = nullptr;
  };
  std::vector<RawFrame> History() const;
  // Back to the configured offsets and no samples (the service starts over on a new timeline).
  void Reset();

  const std::vector<ClockCameraState>& cameras() const { return cams_; }
  // disabled | collecting | uncertain | unobservable | failed | applied | jump
  const std::string& state() const { return state_; }
  const std::string& last_status() const { return last_status_; }  // "" before the first estimate
  const std::string& last_message() const { return last_message_; }
  int64_t estimates() const { return estimates_; }
  int64_t applied() const { return applied_; }
  int64_t jumps() const { return jumps_; }
  // Some estimate was applied or confirmed since the start (or the last Reset): the offsets in use are verified.
  bool verified() const { return verified_; }
  const RecentSamples& estimate_ms() const { return estimate_ms_; }
  // Every estimate's wall / thread-CPU time (ms), in order (benchmarks).
  const std::vector<double>& all_estimate_ms() const { return all_estimate_ms_; }
  const std::vector<double>& all_estimate_cpu_ms() const { return all_estimate_cpu_ms_; }
  // Of those, the perspective refinement's part (docs/math.md §D.5), wall ms, for the estimates that had one.
  const std::vector<double>& all_perspective_ms() const { return all_perspective_ms_; }

 private:
  struct Frame {
    int64_t utime = 0;  // camera clock
    int64_t seq = 0;
    sync::PointMap points;  // every point of the frame (Prepare uses the object points)
  };
  struct Stream {
    std::deque<Frame> frames;       // ascending utime, since the last jump, at most history_us
    std::deque<double> intervals;   // recent frame intervals per seq step (µs)
    int64_t last_utime = 0, last_seq = -1;
    bool have_last = false;
    int64_t generation = 0;
  };
  void DropSamples(int k);

  config::ClockEstimationConfig cfg_;
  std::set<int> object_tags_;
  std::vector<int64_t> configured_;
  std::vector<ClockCameraState> cams_;
  std::vector<Stream> streams_;
  std::string state_, last_status_, last_message_;
  int64_t newest_rig_utime_ = 0;  // µs, newest frame seen on the rig clock
  int64_t next_due_utime_ = 0;    // 0: not yet scheduled
  bool in_flight_ = false;
  bool verified_ = false;
  int64_t estimates_ = 0, applied_ = 0, jumps_ = 0;
  RecentSamples estimate_ms_{64};
  std::vector<double> all_estimate_ms_, all_estimate_cpu_ms_, all_perspective_ms_;
};

// The live estimate in the final result (planar::PlanarResult::clock_offsets, the batch tool's layout): per
// camera whose offset came from an estimate (and the reference), its offset minus the first such camera's and
// its std. Nothing when no estimate was applied or confirmed.
void AddClockOffsets(const ClockEstimator& clocks, planar::PlanarResult* result);

// The estimator's part of the status (StatusReport's clock_* fields, per camera in the estimator's order, which
// is the report's camera_ids order).
void AddClockReport(const ClockEstimator& clocks, StatusReport* report);

}  // namespace rigrecon::reconstruct
