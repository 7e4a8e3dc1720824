#include "reconstruct/reconstructor.h"

#include <algorithm>
#include <chrono>
#include <ctime>

#include "common/check.h"
#include "common/logging.h"
#include "reconstruct/messages.h"

namespace rigrecon::reconstruct {
namespace {

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double WallMs(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

SlidingWindowOptions MakeWindowOptions(const config::ReconstructConfig& r) {
  return {r.window, r.step, r.keyframe_history, r.keyframe_min_coverage};
}

MergePolicy MakeMergePolicy(const config::ReconstructConfig& r) {
  return {r.merge_max_rms_px, r.merge_max_camera_rel, r.merge_min_windows_for_gate, r.reanchor_rms_ratio,
          r.reanchor_min_rig_rms_px};
}

std::vector<std::string> ConfiguredIds(const config::RigConfig& rig) {
  std::vector<std::string> ids;
  for (const auto& c : rig.cameras) ids.push_back(c.id);
  return ids;
}

std::vector<int64_t> ConfiguredOffsets(const config::RigConfig& rig) {
  std::vector<int64_t> offsets;
  for (const auto& c : rig.cameras) offsets.push_back(c.clock_offset_us);
  return offsets;
}

// Checked before any member is built from it.
const config::RigConfig& Checked(const config::RigConfig& rig) {
  rig.Check();
  WindowPlanarOptions(rig.reconstruct).Check();
  if (rig.tags.object_ids.empty()) throw InputError("reconstruct: tags.object_ids is empty (the planar solver needs them)");
  return rig;
}

}  // namespace

// ---- Construction and ingest --------------------------------------------------------------------------------

Reconstructor::Reconstructor(const config::RigConfig& rig, ReconstructorOptions options, PlanarWindowSolver* planar,
                             RefplaneWindowSolver* refplane, ResultSink* sink, std::function<int64_t()> clock)
    : rig_cfg_(Checked(rig)),
      options_(options),
      merge_policy_(MakeMergePolicy(rig.reconstruct)),
      camera_gate_(CameraResidualGate::Options{rig.reconstruct.merge_camera_jump_factor,
                                               rig.reconstruct.merge_camera_jump_floor_px, 20}),
      planar_(planar),
      refplane_(refplane),
      sink_(sink),
      clock_(std::move(clock)),
      names_{rig.lcm.channel_prefix, rig.lcm.channel_suffix},
      sync_(MakeSyncOptions(rig)),
      window_(MakeWindowOptions(rig.reconstruct)),
      trajectory_(rig.reconstruct.max_trajectory_frames),
      clocks_(rig.reconstruct.clock, ConfiguredIds(rig),
             ConfiguredOffsets(rig), {rig.tags.object_ids.begin(), rig.tags.object_ids.end()}),
      queue_(options.async_solve, rig.reconstruct.live_background_nice) {
  RIGRECON_CHECK(planar_ != nullptr);
  RIGRECON_CHECK(sink_ != nullptr);
  context_ = MakeWindowContext(rig);
  frames_accepted_.assign(context_.camera_ids.size(), 0);
  last_frame_utime_.assign(context_.camera_ids.size(), 0);
  bus::TagFrameLimits limits;
  limits.cameras = rig.CameraIds();
  limits.backwards_tolerance_us = rig.reconstruct.backwards_tolerance_us;
  validator_ = std::make_unique<bus::TagFrameValidator>(limits, names_, clock_);
  timeline_ = InputTimeline({std::max<int64_t>(rig.reconstruct.window * rig.reconstruct.period_us,
                                               rig.reconstruct.backwards_tolerance_us + 1)});
  if (!refplane_ || !rig.tags.reference_id) last_refplane_status_ = "NOT_CONFIGURED";
}

Reconstructor::~Reconstructor() = default;  // queue_ (declared last) stops the workers first

void Reconstructor::Attach(bus::MessageRouter* router) {
  router_ = router;
  router->Add<tag_frame_t>(
      names_.TagsPattern(), [this](const tag_frame_t& f, const bus::ReceiveInfo& i) { OnTagFrame(f, i); },
      TimelineValidator());
}

void Reconstructor::Attach(bus::Bus* bus) {
  router_ = &bus->router();
  live_bus_ = true;
  // Queue of 1000 datagrams (~8 s of 4 cameras at 30 fps, ~2 MB): a slow window does not lose frames.
  bus->Subscribe<tag_frame_t>(
      names_.TagsPattern(), [this](const tag_frame_t& f, const bus::ReceiveInfo& i) { OnTagFrame(f, i); },
      TimelineValidator(), 1000);
}

bus::Validator<tag_frame_t> Reconstructor::TimelineValidator() {
  return [this](const tag_frame_t& f, const bus::ReceiveInfo& i) {
    const bus::RejectReason r = validator_->Check(f, i);
    if (r != bus::RejectReason::kNone && r != bus::RejectReason::kTimeBackwards) return r;  // malformed: ignored
    if (!timeline_.Observe(f.utime, Now())) return r;
    StartOver();
    return validator_->Check(f, i);
  };
}

// A new timeline (input_timeline.h): everything learnt from the old one goes; counters and seqs continue.
void Reconstructor::StartOver() {
  WaitForSolves();  // results of the old timeline are completed (published) before everything is reset
  GetLogger("reconstruct")->info("input time went back by {:.1f} s (a replay started over): starting a new reconstruction",
                                 static_cast<double>(timeline_.last_jump_us()) * 1e-6);
  for (const auto& id : context_.camera_ids) validator_->ResetCamera(id);
  sync_ = sync::FrameSynchronizer(MakeSyncOptions(rig_cfg_));
  window_ = SlidingWindow(MakeWindowOptions(rig_cfg_.reconstruct));
  rig_ = AccumulatedRig{};
  trajectory_ = Trajectory(rig_cfg_.reconstruct.max_trajectory_frames);
  last_refplane_utime_ = 0;
  deferred_refplane_.reset();  // WaitForSolves above submitted and completed any that was waiting
  last_window_.reset();
  last_ok_window_.reset();
  std::fill(last_frame_utime_.begin(), last_frame_utime_.end(), 0);
  clocks_.Reset();  // the configured offsets again, as sync_ has them
}

void Reconstructor::OnTagFrame(const tag_frame_t& frame, const bus::ReceiveInfo&) {
  const int k = sync_.CameraIndex(frame.camera_id);
  if (k < 0) return;  // the validator already refuses unknown cameras
  const auto kk = static_cast<std::size_t>(k);
  ++frames_accepted_[kk];
  last_frame_utime_[kk] = std::max(last_frame_utime_[kk], frame.utime);
  context_.image_size[frame.camera_id] = {frame.width, frame.height};
  sync::PointMap points = RolePoints(frame, context_);
  if (const auto moved = clocks_.Observe(k, frame.utime, frame.seq, points)) sync_.SetClockOffset(k, *moved);
  sync_.Add(frame.camera_id, frame.utime, frame.seq, std::move(points));
  for (sync::SyncedFrame& f : sync_.Poll()) OnSynced(std::move(f));
  if (clocks_.Due()) EstimateClocks();
}

void Reconstructor::EstimateClocks() {
  std::shared_ptr<ClockJob> job = clocks_.Prepare();
  if (!job) return;
  planar::PlanarPipelineOptions calibrated;  // every camera's intrinsics: refined in the perspective model (§D.5)
  if (UsePerspectiveWhereCalibrated(rig_cfg_, &calibrated)) {
    // Calibrated rig: never the affine subspace estimate (biased or failing on near rigs, docs/math.md §D.5). Once
    // the offsets in use are verified, the refinement against the service's motion; before (the service's motion
    // is built on unverified clocks), or while the service has no usable motion, the start from the tracks.
    const bool against_motion = clocks_.verified() &&
                                AttachPerspectiveMotion(rig_.model, trajectory_.poses(), calibrated.intrinsics,
                                                        rig_cfg_.reconstruct.clock.max_offset_us, job.get());
    if (!against_motion) AttachTracksStart(calibrated, rig_cfg_.reconstruct.clock.max_offset_us, job.get());
  }
  queue_.Submit(SolveQueue::Lane::kClock, [job] { ClockEstimator::Execute(job.get()); },
                [this, job] { CompleteClock(*job); });
}

// New offsets re-stamp the frames still in the synchroniser; a large change also starts a new reconstruction
// (window history, rig estimate, trajectory: all built on the old clocks). Counters and seqs continue.
void Reconstructor::CompleteClock(const ClockJob& job) {
  const ClockDecision d = clocks_.Complete(job, options_.deterministic);
  for (const auto& [k, offset] : d.new_offsets) sync_.SetClockOffset(k, offset);
  if (!d.note.empty()) GetLogger("reconstruct")->info("{}", d.note);
  if (!d.restart) return;
  ++clock_epoch_;
  // The history again from the raw frames held by the estimator, synchronised with the new offsets (no window is
  // solved on the way; the next frame makes one due).
  sync::SyncOptions so = MakeSyncOptions(rig_cfg_);
  for (const ClockCameraState& c : clocks_.cameras()) so.clock_offset_us[c.id] = c.offset_us;
  sync_ = sync::FrameSynchronizer(so);
  window_ = SlidingWindow(MakeWindowOptions(rig_cfg_.reconstruct));
  for (const ClockEstimator::RawFrame& f : clocks_.History()) {
    sync_.Add(context_.camera_ids[static_cast<std::size_t>(f.camera)], f.camera_utime, f.seq, *f.points);
    for (sync::SyncedFrame& s : sync_.Poll()) window_.Add(std::move(s));
  }
  rig_ = AccumulatedRig{};
  trajectory_ = Trajectory(rig_cfg_.reconstruct.max_trajectory_frames);
  last_window_.reset();
  last_ok_window_.reset();
}

void Reconstructor::OnSynced(sync::SyncedFrame frame) {
  ++stats_.synced_frames;
  if (window_.Add(std::move(frame))) SolveWindow();
}

// ---- One window: prepare (loop thread), execute (worker when async), complete (loop thread) -----------------

struct Reconstructor::PlanarJob {
  PlanarInput input;                  // prepared on the loop thread
  planar::PlanarPipelineOptions options;
  int64_t window_utime = 0;           // µs, rig clock, newest synchronised frame of the window
  int64_t newest_exposure_utime = 0;  // µs, its newest exposure (latency reference)
  bool after_finish = false;          // solved by Finish(): not a live latency sample
  int64_t clock_epoch = 0;            // a window prepared before new clock offsets restarted is not merged
  double prepare_ms = 0, prepare_cpu_ms = 0;
  planar::PlanarResult estimate;      // filled by ExecutePlanar
  double execute_ms = 0, execute_cpu_ms = 0;
};

struct Reconstructor::RefplaneJob {
  RefplaneInput input;
  int reference_id = 0;
  std::string note;   // appended to the published message (object points left out)
  int64_t utime = 0;  // µs, rig clock, newest synchronised frame
  double prepare_ms = 0;
  refplane::RefPlaneResult estimate;
  double execute_ms = 0;
};

void Reconstructor::SolveWindow() {
  // Live, while the rig has no estimate, a due window is not queued behind the running solve: prepared now it
  // would have no warm start and be solved cold as well. On the table rig the first (cold, multi-start) window
  // took 0.15-0.45 s, longer than the 0.33 s to the next window in some runs; the second then also went cold
  // (0.9 s) and the start-up windows stacked up. The window stays due (SlidingWindow::Add) and is taken at the
  // first frame after that solve completed, warm.
  if (rig_.model.empty() && queue_.Busy(SolveQueue::Lane::kPlanar)) {
    ++stats_.windows_held;
    return;
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  const KeyframeSelection sel = window_.Take();
  std::shared_ptr<PlanarJob> job = PreparePlanar(sel);
  job->prepare_ms = WallMs(wall0);  // keyframe selection included
  job->prepare_cpu_ms = ThreadCpuMs() - cpu0;
  const config::ReconstructConfig& rc = rig_cfg_.reconstruct;
  if (refplane_ && rig_cfg_.tags.reference_id &&
      (last_refplane_utime_ == 0 || Now() - last_refplane_utime_ >= rc.refplane_period_us)) {
    if (queue_.Busy(SolveQueue::Lane::kRefplane) || deferred_refplane_) {
      ++stats_.refplane_skipped;  // the previous one is still running or waiting: try again at the next window
    } else {
      last_refplane_utime_ = Now();
      // Prepared from this window's keyframes now, started when the planar solve completes
      // (SubmitDeferredRefplane): the two then do not share the cores, and the reference-plane solve has the
      // gap until the next window to itself (docs/architecture.md "Where each policy lives").
      deferred_refplane_ = PrepareRefplane(sel.indices);
    }
  }
  if (queue_.Submit(SolveQueue::Lane::kPlanar, [this, job] { ExecutePlanar(job.get()); },
                    [this, job] { CompletePlanar(job.get()); })) {
    ++stats_.windows_superseded;
  }
}

std::shared_ptr<Reconstructor::PlanarJob> Reconstructor::PreparePlanar(const KeyframeSelection& sel) {
  auto job = std::make_shared<PlanarJob>();
  job->input = PlanarObservations(window_.history(), sel.indices, context_);
  job->options = WindowPlanarOptions(rig_cfg_.reconstruct);
  UsePerspectiveWhereCalibrated(rig_cfg_, &job->options);  // intrinsics of every camera: docs/math.md §D.3
  if (queue_.async()) {  // live (replay and tests solve inline, one thread: bit-identical results)
    job->options.time_budget_ms = rig_cfg_.reconstruct.live_refine_budget_ms;
    job->options.perspective.num_threads = rig_cfg_.reconstruct.live_solver_threads;
  }
  // Warm start (planar::PlanarPipelineOptions::initial); used only where the closed form is not degenerate.
  if (rig_cfg_.reconstruct.warm_start && job->options.refine) {
    job->options.initial = WarmStartFromRig(rig_.model, window_.history(), sel.indices, context_);
  }
  // While the clock offsets in use are still unverified (live estimation on, no estimate yet), a window's frames
  // may be up to reconstruct.clock.max_offset_us apart and its warm RMS above the 2 px warm gate: kept warm up to
  // the merge gate instead of a cold multi-start (four in a row before the first estimate, 0.25-0.35 s each, in a
  // table run with offsets of +-40 ms untold), since the estimate that follows restarts the reconstruction anyway
  // (docs/math.md §D.3 "Warm start").
  if (rig_cfg_.reconstruct.clock.estimate && !clocks_.verified()) {
    job->options.perspective_max_warm_rms_px =
        std::max(job->options.perspective_max_warm_rms_px, rig_cfg_.reconstruct.merge_max_rms_px);
  }
  job->window_utime = window_.newest().utime;
  job->newest_exposure_utime = window_.newest().newest_exposure_utime;
  job->after_finish = finished_;
  job->clock_epoch = clock_epoch_;
  return job;
}

// Worker thread when async: touches only the job and the planar solver.
void Reconstructor::ExecutePlanar(PlanarJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  planar::PlanarResult& e = job->estimate;
  if (job->input.obs.cameras.empty()) {
    e = planar::FailedPlanarResult(planar::PlanarMotionStatus::kNoObservations,
                                   "no camera sees an object point in every keyframe");
  } else {
    e = planar_->Solve(job->input.obs, job->options);
  }
  if (e.solution.utimes.empty() && e.ok()) e.solution.utimes = job->input.key_utimes;
  job->execute_ms = WallMs(wall0);
  job->execute_cpu_ms = ThreadCpuMs() - cpu0;
}

void Reconstructor::CompletePlanar(PlanarJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  planar::PlanarResult e = std::move(job->estimate);
  last_missing_cameras_ = Join(job->input.missing);
  ++stats_.windows;
  std::string note;
  planar::PlanarResult published = e;
  if (e.ok() && job->clock_epoch == clock_epoch_) {
    ++stats_.windows_ok;
    e.solution = planar::ToAxisFrame(e.solution);
    MergeDecision decision = DecideMerge(e, rig_, merge_policy_);
    GateCameraJump(camera_gate_.Judge(PerCameraRmsPx(e.solution, job->input.obs)), &decision);
    if (decision.action == MergeAction::kRejectCameraJump) ++stats_.windows_gated;
    ApplyMerge(decision, &rig_);
    if (decision.merges()) ++stats_.windows_merged;
    if (decision.action == MergeAction::kReanchor) {
      ++stats_.reanchored;
      // The poses so far came from the replaced estimate, in its rig frame and with its errors (a table run's
      // first window posed its 60 frames at ~100 px through the accumulated cameras, and the final estimate was
      // NUMERICAL_FAILURE at 30 px with every window OK at 0.2 px): the trajectory starts again from the
      // frames still in the history, posed with the new estimate. Poses older than the history are dropped.
      trajectory_ = Trajectory(rig_cfg_.reconstruct.max_trajectory_frames);
    }
    if (decision.action == MergeAction::kNotAligned) ++stats_.windows_not_aligned;
    published = std::move(decision.published);
    note = std::move(decision.note);
    trajectory_.Extend(window_.history(), rig_.model, context_.camera_ids);
    last_ok_window_ = published;
  }
  if (!job->input.missing.empty()) {
    note += std::string(note.empty() ? "" : "; ") + "cameras without points in every keyframe: " + last_missing_cameras_;
  }
  if (!note.empty()) published.message += std::string(published.message.empty() ? "" : "; ") + note;
  last_planar_status_ = planar::StatusName(e.status);
  last_window_ = published;

  const double solve_ms = job->prepare_ms + job->execute_ms + WallMs(wall0);
  stats_.solve_ms.push_back(solve_ms);
  stats_.solve_cpu_ms.push_back(job->prepare_cpu_ms + job->execute_cpu_ms + ThreadCpuMs() - cpu0);
  solve_ms_.Add(solve_ms);
  // Against the frames' clock: a replayed log's exposure times are not today's (input_timeline.h).
  const double latency_ms =
      static_cast<double>(Now() - timeline_.clock_offset_us() - job->newest_exposure_utime) / 1000.0;
  if (!job->after_finish) {  // the window Finish() solves after the input ended is no live result
    latency_ms_.Add(latency_ms);
    stats_.latency_ms.Add(latency_ms);
  }
  // Cameras: the accumulated rig estimate when this window was merged into it, else the window's own.
  std::vector<planar::PlanarCameraSolution> cameras;
  if (published.ok() && !rig_.model.empty()) {
    for (const auto& [id, c] : rig_.model.cameras) cameras.push_back(c);
  } else {
    cameras = published.solution.cameras;
  }
  const PlanarMessageInfo info{job->window_utime, planar_seq_++, latency_ms, options_.deterministic ? 0.0 : solve_ms};
  sink_->OnPlanar(PlanarMotionMessage(published, cameras, info));
  SubmitDeferredRefplane();
}

void Reconstructor::SubmitDeferredRefplane() {
  if (!deferred_refplane_) return;
  std::shared_ptr<RefplaneJob> rjob = std::move(deferred_refplane_);
  deferred_refplane_.reset();
  queue_.Submit(SolveQueue::Lane::kRefplane, [this, rjob] { ExecuteRefplane(rjob.get()); },
                [this, rjob] { CompleteRefplane(rjob.get()); });
}

std::shared_ptr<Reconstructor::RefplaneJob> Reconstructor::PrepareRefplane(const std::vector<int>& keyframes) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto job = std::make_shared<RefplaneJob>();
  job->reference_id = *rig_cfg_.tags.reference_id;
  // The object points of a keyframe are one static scene only when every camera saw them at the same instant,
  // i.e. when the cameras' clock offsets are trusted: as configured (estimation disabled) or confirmed by the live
  // estimate. Otherwise (still collecting, uncertain, a jump) the solve uses the static tags alone: offsets of
  // +-40 ms made the table demo's world-tag corners 13 mm wrong instead of 1.6 mm (docs/math.md §B.14).
  const std::string& clock_state = clocks_.state();
  const bool clocks_trusted = clock_state == "disabled" || clock_state == "applied";
  int object_frames = rig_cfg_.reconstruct.refplane_max_object_frames;
  if (!clocks_trusted && object_frames > 0) {
    object_frames = 0;
    job->note = "object points left out: camera clock offsets not confirmed (clock_state " + clock_state + ")";
  }
  job->input = RefplaneObservations(window_.history(), keyframes, context_, job->reference_id, object_frames);
  job->utime = window_.newest().utime;
  job->prepare_ms = WallMs(wall0);
  return job;
}

// Worker thread when async: touches only the job and the reference-plane solver.
void Reconstructor::ExecuteRefplane(RefplaneJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  refplane::RefPlaneResult& r = job->estimate;
  const io::Observations& obs = job->input.obs;
  if (obs.frames.size() < 2) {
    r.status = r.linear_status = refplane::Status::kTooFewViews;
    r.message = std::to_string(obs.frames.size()) + " camera(s) see the reference tag " +
                std::to_string(job->reference_id) + "; need 2";
  } else {
    r = refplane_->Solve(obs, job->input.reference);
  }
  job->execute_ms = WallMs(wall0);
}

void Reconstructor::CompleteRefplane(RefplaneJob* job) {
  const refplane::RefPlaneResult& r = job->estimate;
  ++stats_.refplane_solves;
  if (r.ok()) ++stats_.refplane_ok;
  stats_.refplane_ms.push_back(job->prepare_ms + job->execute_ms);
  last_refplane_status_ = r.status_name();
  refplane_t msg = RefplaneMessage(r, job->utime, refplane_seq_++, options_.deterministic);
  if (!job->note.empty()) msg.message += (msg.message.empty() ? "" : "; ") + job->note;
  sink_->OnRefplane(msg);
}

// ---- Completions, status, end of input ------------------------------------------------------------------------

void Reconstructor::PollCompletions() { queue_.Poll(); }

void Reconstructor::WaitForSolves() { queue_.WaitIdle(); }

std::string Reconstructor::state() const {
  if (finished_) return "stopping";
  if (stats_.windows == 0) return "waiting";
  if (last_planar_status_ != "OK" || !last_missing_cameras_.empty()) return "degraded";
  return "running";
}

reconstruct_status_t Reconstructor::MakeStatus(const std::string& st) {
  StatusReport r;
  r.utime = Now();
  r.seq = status_seq_++;
  r.state = st;
  r.camera_ids = context_.camera_ids;
  r.frames_accepted = frames_accepted_;
  r.last_frame_utime = last_frame_utime_;
  if (router_) r.rejects = router_->counters().Snapshot(false);
  if (camera_gate_.gated() > 0) r.rejects.emplace_back("camera_residual_jump", camera_gate_.gated());
  // Live: datagrams the kernel dropped on this process's sockets before liblcm saw them (full receive buffer;
  // SECURITY.md "Exposure of the bus"), summed over its UDP sockets since they were opened.
  if (live_bus_) {
    const int64_t drops = bus::UdpReceiveDrops();
    if (drops > 0) r.rejects.emplace_back("udp_receive_drops", drops);
  }
  for (std::size_t k = 0; k < context_.camera_ids.size(); ++k) {
    r.sync_too_late += sync_.stats(static_cast<int>(k)).too_late;
    r.sync_duplicates += sync_.stats(static_cast<int>(k)).duplicates;
  }
  r.window_fill = window_.fill();
  r.window_size = rig_cfg_.reconstruct.window;
  r.windows = stats_.windows;
  r.windows_ok = stats_.windows_ok;
  r.last_planar_status = last_planar_status_;
  r.last_refplane_status = last_refplane_status_;
  if (!options_.deterministic) {
    r.solve_ms_p50 = solve_ms_.Percentile(50);
    r.solve_ms_p99 = solve_ms_.Percentile(99);
  }
  r.latency_ms_p50 = latency_ms_.Percentile(50);
  r.latency_ms_p99 = latency_ms_.Percentile(99);
  AddClockReport(clocks_, &r);
  return StatusMessage(r);
}

void Reconstructor::Tick() {
  queue_.Poll();
  const int64_t now = Now();
  if (now <= 0) return;
  const int64_t period = rig_cfg_.reconstruct.status_period_us;
  if (next_status_utime_ == 0) next_status_utime_ = now + period;
  if (now < next_status_utime_) return;
  next_status_utime_ += period;
  if (next_status_utime_ <= now) next_status_utime_ = now + period;
  sink_->OnStatus(MakeStatus(state()));
}

void Reconstructor::Finish(bool solve_pending) {
  if (finished_) return;
  // Results of solves already running are still published; a waiting window is solved only if asked. From
  // here on every solve runs inline.
  queue_.StopAsync(/*finish_waiting=*/solve_pending);
  finished_ = true;
  SubmitDeferredRefplane();  // its window's planar job was superseded or dropped: solved now, inline
  if (solve_pending) {
    for (sync::SyncedFrame& f : sync_.Flush()) OnSynced(std::move(f));
    if (window_.Pending()) SolveWindow();
  }
  // The final estimate's trajectory: the frames the history still holds posed again with the final cameras
  // (trajectory.h; their poses were made with the estimate of their time, the first windows' the least accurate).
  if (!rig_.model.empty()) {
    trajectory_.Repose(window_.history(), rig_.model, context_.camera_ids);
  }
  sink_->OnStatus(MakeStatus("stopping"));
}

planar::PlanarResult Reconstructor::RigEstimate() const {
  RigEstimateInputs in;
  in.rig = &rig_.model;
  in.trajectory = &trajectory_.poses();
  in.trajectory_rms_px = trajectory_.rms_px();
  in.last_window = last_window_;
  in.last_ok_window = last_ok_window_;
  in.synced_frames = stats_.synced_frames;
  in.windows = stats_.windows;
  in.window_size = rig_cfg_.reconstruct.window;
  in.max_rms_px = rig_cfg_.reconstruct.merge_max_rms_px;
  for (double ms : stats_.solve_ms) in.total_solve_ms += ms;
  planar::PlanarResult result = RigEstimateResult(in);
  AddClockOffsets(clocks_, &result);
  return result;
}

}  // namespace rigrecon::reconstruct
