// The reconstruction service's orchestration (docs/architecture.md §1), as a library class that tests drive
// directly and that services/reconstruct/main.cc runs live (LCM) or on a log (replay). Each stage is a part
// with its own file and unit test; this class only wires them:
//
//   ingest   TAGS_<cam> through bus::MessageRouter (SafeDecode, TagFrameValidator: configured cameras only)
//   sync     sync::FrameSynchronizer (clock offsets, interpolation within the tolerance, bounded buffers)
//   window   SlidingWindow (sliding_window.h): history, step counter, keyframes (keyframes.h, docs/math.md §C.1)
//   solve    PlanarObservations / RefplaneObservations (solver_inputs.h) -> PlanarWindowSolver / RefplaneWindowSolver
//            (solvers.h) on the SolveQueue (solve_queue.h: worker threads live, inline in replay); the
//            reference-plane solve at most once per refplane_period_us
//   merge    DecideMerge / ApplyMerge (merge_policy.h): every OK window aligned to the accumulated rig
//            estimate (continuity.h, docs/math.md §A.9) and merged, re-anchored or rejected
//   poses    Trajectory (trajectory.h): every synchronised frame's pose from the accumulated cameras
//   clock    ClockEstimator (clock_estimator.h, docs/math.md §D.4): the cameras' clock offsets re-estimated from
//            their raw tracks on the SolveQueue's clock lane, applied to the synchroniser once certain
//   publish  messages.h: planar_motion_t per window, refplane_t per reference-plane solve, reconstruct_status_t
//            every status_period_us (message time in replay). A status other than OK is published, not hidden.
//
// Every parameter comes from the rig YAML (config::ReconstructConfig, docs/formats.md); ReconstructorOptions
// only says how the service runs (replay or live).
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
#include <optional>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "bus/router.h"
#include "bus/tag_frame_validator.h"
#include "bus/udp_drops.h"
#include "common/percentiles.h"
#include "config/rig_config.h"
#include "reconstruct/camera_gate.h"
#include "reconstruct/clock_estimator.h"
#include "reconstruct/continuity.h"
#include "reconstruct/merge_policy.h"
#include "reconstruct/result_json.h"
#include "reconstruct/sliding_window.h"
#include "reconstruct/solve_queue.h"
#include "reconstruct/solver_inputs.h"
#include "reconstruct/input_timeline.h"
#include "reconstruct/solvers.h"
#include "reconstruct/trajectory.h"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/tag_frame_t.hpp"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

// How the service runs; everything else is the rig YAML's reconstruct: section (config::ReconstructConfig).
struct ReconstructorOptions {
  bool deterministic = false;  // publish wall-clock durations as 0 (replay)
  bool async_solve = false;    // live: solve on the SolveQueue's worker threads so that ingest never waits;
                               // results are published from Tick() (or PollCompletions()). false: every solve
                               // inline (replay, tests). The live service takes reconstruct.live_async_solve.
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
  int64_t windows_gated = 0;      // OK windows not merged because a camera's residual jumped (camera_gate.h)
  int64_t refplane_solves = 0;
  int64_t refplane_ok = 0;
  int64_t windows_superseded = 0;  // async: a due window replaced a waiting one (never solved)
  int64_t refplane_skipped = 0;    // async: a due reference-plane solve skipped, the previous one still running
  int64_t windows_held = 0;        // async: frames at which a due window waited for the running solve because the
                                   // rig had no estimate to start it warm (Reconstructor::SolveWindow)
  std::vector<double> solve_ms;   // wall clock per planar window (selection + solve + merge), in order
  std::vector<double> solve_cpu_ms;  // the same on the CPU clock of the threads doing it (robust on a shared machine)
  std::vector<double> refplane_ms;   // wall clock per reference-plane solve (assembly + solve)
  RecentSamples latency_ms{4096}; // clock() at publish - newest exposure of the window
};

class Reconstructor {
 public:
  // `refplane` may be null (then no reference-plane solves). `clock` gives now in µs. Sink and solvers must
  // outlive the Reconstructor. Throws InputError for a bad configuration (rig.Check()).
  Reconstructor(const config::RigConfig& rig, ReconstructorOptions options, PlanarWindowSolver* planar,
                RefplaneWindowSolver* refplane, ResultSink* sink, std::function<int64_t()> clock);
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
  // Async: blocks until every worker is idle, then PollCompletions() (tests; a replay-like async run).
  void WaitForSolves();
  // Async: readable when a solve has finished (an eventfd; poll() it next to the bus). -1 otherwise.
  int completion_fd() const { return queue_.fd(); }
  // End of input: flushes the synchroniser, solves a last window if frames are pending (and `solve_pending`;
  // the live service skips it so that it stops within a second), publishes a final status "stopping".
  void Finish(bool solve_pending = true);

  // The accumulated rig estimate and the whole trajectory in the rigrecon.planar_result/1 layout.
  planar::PlanarResult RigEstimate() const;
  const RigModel& rig_model() const { return rig_.model; }
  const std::vector<FramePose>& trajectory() const { return trajectory_.poses(); }
  const ReconstructorStats& stats() const { return stats_; }
  const sync::FrameSynchronizer& synchronizer() const { return sync_; }
  std::string state() const;
  reconstruct_status_t MakeStatus(const std::string& state);
  std::optional<planar::PlanarResult> last_window() const { return last_window_; }
  const ClockEstimator& clock_estimator() const { return clocks_; }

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
  void SubmitDeferredRefplane();  // the reference-plane job prepared with a window, if any
  int64_t Now() const { return clock_ ? clock_() : 0; }
  // The TAGS_ validator behind InputTimeline (input_timeline.h): a replay starting over -> StartOver().
  bus::Validator<tag_frame_t> TimelineValidator();
  void StartOver();
  // Clock offsets (clock_estimator.h): an estimate on the clock lane, and what its result changes.
  void EstimateClocks();
  void CompleteClock(const ClockJob& job);

  // Configuration and collaborators.
  config::RigConfig rig_cfg_;
  ReconstructorOptions options_;
  MergePolicy merge_policy_;
  CameraResidualGate camera_gate_;
  bool live_bus_ = false;  // Attach(bus::Bus*): the kernel's UDP drops are reported in the status
  PlanarWindowSolver* planar_;
  RefplaneWindowSolver* refplane_;
  ResultSink* sink_;
  std::function<int64_t()> clock_;
  bus::ChannelNames names_;
  std::unique_ptr<bus::TagFrameValidator> validator_;
  InputTimeline timeline_{InputTimelineOptions{1}};
  bus::MessageRouter* router_ = nullptr;
  WindowContext context_;  // cameras, tag roles, image sizes (solver_inputs.h)

  // The stages.
  sync::FrameSynchronizer sync_;
  SlidingWindow window_;
  AccumulatedRig rig_;
  Trajectory trajectory_;

  // What the status and the final result report.
  std::vector<int64_t> frames_accepted_, last_frame_utime_;
  std::optional<planar::PlanarResult> last_window_, last_ok_window_;
  std::string last_planar_status_, last_refplane_status_, last_missing_cameras_;
  int64_t planar_seq_ = 0, refplane_seq_ = 0, status_seq_ = 0;
  int64_t next_status_utime_ = 0;
  int64_t last_refplane_utime_ = 0;
  std::shared_ptr<RefplaneJob> deferred_refplane_;  // prepared with a window, submitted when a planar solve completes
  RecentSamples solve_ms_{64}, latency_ms_{64};
  ReconstructorStats stats_;
  bool finished_ = false;
  ClockEstimator clocks_;
  int64_t clock_epoch_ = 0;  // +1 when new clock offsets restart the reconstruction
  SolveQueue queue_;  // last: its workers stop before the rest goes
};

// PlanarResultJson (the final rig estimate as rigrecon.planar_result/1): result_json.h.

}  // namespace rigrecon::reconstruct
