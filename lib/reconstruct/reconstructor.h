// The reconstruction service's logic (docs/architecture.md §1), as a library class that tests drive directly and that
// services/reconstruct/main.cc runs live (LCM) or on a log (replay).
//
//   ingest   TAGS_<cam> through bus::MessageRouter (SafeDecode, TagFrameValidator: configured cameras only)
//   sync     sync::FrameSynchronizer (clock offsets, interpolation within the tolerance, bounded buffers)
//   window   the last keyframe_history synchronised frames; every S of them a window of F keyframes spread in
//            image motion (keyframes.h, MATH C.1) is solved
//   solve    PlanarSolver on the object's tags (points missing in any window frame dropped, per camera);
//            RefplaneSolver when a reference tag is configured (at most once per refplane_period_us)
//   continue every OK window aligned to the accumulated rig estimate and merged (continuity.h); every
//            synchronised frame's pose estimated from the accumulated cameras -> one continuous trajectory
//   publish  planar_motion_t per window, refplane_t per refplane solve, reconstruct_status_t every
//            status_period_us (message time in replay). A status other than OK is published, not hidden.
//
// Time: the injected clock gives "now" (live: the system clock; replay: the log's event times), and every
// other time comes from message utimes, so a replay is deterministic. With `deterministic` set, the fields
// measured on the wall clock (solve times) are published as 0 so that two replays are byte-identical; they
// are still measured and available through stats().
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "bus/router.h"
#include "bus/tag_frame_validator.h"
#include "common/percentiles.h"
#include "config/rig_config.h"
#include "reconstruct/continuity.h"
#include "reconstruct/input_timeline.h"
#include "reconstruct/keyframes.h"
#include "reconstruct/solve_worker.h"
#include "reconstruct/solvers.h"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/tag_frame_t.hpp"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

struct ReconstructorOptions {
  bool deterministic = false;            // publish wall-clock durations as 0 (replay)
  int64_t status_period_us = 1'000'000;  // µs between reconstruct_status_t
  int64_t refplane_period_us = 2'000'000;// µs, minimum time between two reference-plane solves (it runs in the loop)
  double keyframe_min_coverage = 0.8;    // keyframes.h
  int refplane_max_object_frames = 2;    // object points of at most this many window frames in a refplane solve
                                         // (2 keeps S small enough for the dense path: ~5 ms instead of seconds)
  double merge_max_rms_px = 5.0;         // a window with a larger reprojection RMS is published, not merged
  double merge_max_camera_rel = 0.3;     // a window whose aligned cameras differ more (relative) is not merged
  int merge_min_windows_for_gate = 3;    // ... once this many windows are merged
  double reanchor_rms_ratio = 0.25;      // a window this much better (RMS) than the rig estimate replaces it
                                         // (aligned into the rig frame first, so the frame is kept) ...
  double reanchor_min_rig_rms_px = 0.2;  // ... when the estimate's RMS is above this (not at the noise floor)
  int64_t sync_max_delay_us = -1;        // FrameSynchronizer max_delay_us (< 0: tolerance + period)
  int64_t backwards_tolerance_us = 200'000;  // validator: how late (out of order) a frame may arrive
  int64_t max_trajectory_frames = 0;     // 0 = keep the whole trajectory (about 50 B per synchronised frame)
  bool warm_start = true;                // refine each window from the rig estimate once there is one
                                         // (PlanarSolveOptions::initial); the closed form still runs
  double live_refine_budget_ms = 25.0;   // async only: wall-clock budget of a window's refinement (the
                                         // closed form, ~5 ms, is not cut); keeps live latency bounded
  bool async_solve = false;              // live: solve on two worker threads (planar, reference plane) so that
                                         // ingest never waits for a solve; results are published from Tick()
                                         // (or PollCompletions()). false: every solve inline (replay, tests).
  void Check() const;                    // throws InputError
};

// Receives the results; the live service publishes them on LCM, replay writes them to a log.
class ResultSink {
 public:
  virtual ~ResultSink() = default;
  virtual void OnPlanar(const planar_motion_t& msg) = 0;
  virtual void OnRefplane(const refplane_t& msg) = 0;
  virtual void OnStatus(const reconstruct_status_t& msg) = 0;
};

struct ReconstructorStats {
  int64_t synced_frames = 0;
  int64_t windows = 0;            // planar solves
  int64_t windows_ok = 0;
  int64_t windows_merged = 0;
  int64_t windows_not_aligned = 0;
  int64_t reanchored = 0;         // windows that replaced the rig estimate
  int64_t refplane_solves = 0;
  int64_t refplane_ok = 0;
  int64_t windows_superseded = 0;  // async: a due window replaced a waiting one (never solved)
  int64_t refplane_skipped = 0;    // async: a due reference-plane solve skipped, the previous one still running
  std::vector<double> solve_ms;   // wall clock per planar window (selection + solve + merge), in order
  std::vector<double> solve_cpu_ms;  // the same on the CPU clock of the threads doing it (robust on a shared machine)
  std::vector<double> refplane_ms;   // wall clock per reference-plane solve (assembly + solve)
  RecentSamples latency_ms{4096}; // clock() at publish - newest exposure of the window
};

class Reconstructor {
 public:
  // `refplane` may be null (then no reference-plane solves). `clock` gives now in µs. Sink and solvers must
  // outlive the Reconstructor. Throws InputError for a bad configuration.
  Reconstructor(const config::RigConfig& rig, ReconstructorOptions options, PlanarSolver* planar,
                RefplaneSolver* refplane, ResultSink* sink, std::function<int64_t()> clock);
  ~Reconstructor();  // stops the workers (async)

  // Subscribes this reconstructor's TAGS_ handler (with the validator) on `router`; the router's reject
  // counters are reported in the status messages.
  void Attach(bus::MessageRouter* router);
  // Live: subscribes through the bus (LCM + the same validated path); the bus's counters are reported.
  void Attach(bus::Bus* bus);

  // The handler (Attach wires it); `frame` already validated.
  void OnTagFrame(const tag_frame_t& frame, const bus::ReceiveInfo& info);
  // Publishes finished solves (async) and the status when due. Call after every message and at least every
  // 100 ms when live.
  void Tick();
  // Async: publishes the solves the workers have finished (Tick() calls it). No-op otherwise.
  void PollCompletions();
  // Async: blocks until both workers are idle, then PollCompletions() (tests; a replay-like async run).
  void WaitForSolves();
  // Async: readable when a solve has finished (an eventfd; poll() it next to the bus). -1 otherwise.
  int completion_fd() const { return completion_fd_; }
  // End of input: flushes the synchroniser, solves a last window if frames are pending (and `solve_pending`;
  // the live service skips it so that it stops within a second), publishes a final status "stopping".
  void Finish(bool solve_pending = true);

  // The accumulated rig estimate and the whole trajectory in the rigrecon.planar_result/1 layout.
  PlanarEstimate RigEstimate() const;
  const RigModel& rig_model() const { return rig_; }
  const std::vector<FramePose>& trajectory() const { return trajectory_; }
  const ReconstructorStats& stats() const { return stats_; }
  const sync::FrameSynchronizer& synchronizer() const { return sync_; }
  std::string state() const;
  reconstruct_status_t MakeStatus(const std::string& state);
  std::optional<PlanarEstimate> last_window() const { return last_window_; }

 private:
  struct PlanarJob;
  struct RefplaneJob;
  void OnSynced(sync::SyncedFrame frame);
  void SolveWindow();
  // A window in three steps: Prepare (loop thread: keyframes, observations), Execute (the solver only; a
  // worker thread when async), Complete (loop thread: merge, trajectory, publish).
  std::shared_ptr<PlanarJob> PreparePlanar(const KeyframeSelection& sel);
  void ExecutePlanar(PlanarJob* job);
  void CompletePlanar(PlanarJob* job);
  std::shared_ptr<RefplaneJob> PrepareRefplane(const std::vector<int>& keyframes);
  void ExecuteRefplane(RefplaneJob* job);
  void CompleteRefplane(RefplaneJob* job);
  void UpdateTrajectory();
  planar_motion_t ToMessage(const PlanarEstimate& e, int64_t utime, double spread, double latency_ms, double solve_ms);
  int64_t Now() const { return clock_ ? clock_() : 0; }
  // The TAGS_ validator behind InputTimeline (input_timeline.h): a replay starting over -> StartOver().
  bus::Validator<tag_frame_t> TimelineValidator();
  void StartOver();

  config::RigConfig rig_cfg_;
  ReconstructorOptions options_;
  PlanarSolver* planar_;
  RefplaneSolver* refplane_;
  ResultSink* sink_;
  std::function<int64_t()> clock_;
  bus::ChannelNames names_;
  std::unique_ptr<bus::TagFrameValidator> validator_;
  InputTimeline timeline_{InputTimelineOptions{1}};
  bus::MessageRouter* router_ = nullptr;
  sync::FrameSynchronizer sync_;
  std::vector<std::string> camera_ids_;
  std::set<int> object_tags_, static_tags_;
  std::map<std::string, std::pair<int, int>> image_size_;  // per camera, newest
  std::vector<int64_t> frames_accepted_, last_frame_utime_;
  std::deque<sync::SyncedFrame> history_;
  int since_solve_ = 0;
  RigModel rig_;
  double rig_rms_px_ = 0;            // RMS of the windows in the rig estimate (running mean)
  std::vector<FramePose> trajectory_;
  int64_t trajectory_until_ = 0;     // rig utime of the newest frame with a pose
  double traj_sq_sum_ = 0;
  int64_t traj_obs_ = 0;
  std::optional<PlanarEstimate> last_window_;
  std::optional<PlanarEstimate> last_ok_window_;
  std::string last_planar_status_ = "";
  std::string last_refplane_status_ = "";
  std::string last_missing_cameras_;
  int64_t planar_seq_ = 0, refplane_seq_ = 0, status_seq_ = 0;
  int64_t next_status_utime_ = 0;
  int64_t last_refplane_utime_ = 0;
  RecentSamples solve_ms_{64}, latency_ms_{64};
  ReconstructorStats stats_;
  bool finished_ = false;
  // Async solving (options_.async_solve): completion queue filled by the workers, drained by PollCompletions.
  bool async_ = false;
  int completion_fd_ = -1;
  std::mutex done_mu_;
  std::vector<std::shared_ptr<PlanarJob>> planar_done_;
  std::vector<std::shared_ptr<RefplaneJob>> refplane_done_;
  std::unique_ptr<SolveWorker> planar_worker_, refplane_worker_;  // last: stopped before the rest goes
};

// rigrecon.planar_result/1 JSON text (docs/formats.md); with `zero_times` the wall-clock solve time is 0.
std::string PlanarResultJson(const PlanarEstimate& e, bool zero_times);

}  // namespace rigrecon::reconstruct
