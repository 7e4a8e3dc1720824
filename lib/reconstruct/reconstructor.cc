#include "reconstruct/reconstructor.h"
#include "io/json_util.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <set>

#include <sys/eventfd.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/check.h"
#include "common/logging.h"
#include "reconstruct/keyframes.h"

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

int TagOf(const std::string& point_id) {
  const auto colon = point_id.find(':');
  try {
    return std::stoi(point_id.substr(0, colon));
  } catch (...) {
    return -1;
  }
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

}  // namespace

void ReconstructorOptions::Check() const {
  if (status_period_us <= 0) throw InputError("reconstruct: status_period_us must be positive");
  if (refplane_period_us < 0) throw InputError("reconstruct: refplane_period_us must be >= 0");
  if (!(keyframe_min_coverage >= 0 && keyframe_min_coverage <= 1)) {
    throw InputError("reconstruct: keyframe_min_coverage must be in [0, 1]");
  }
  if (refplane_max_object_frames < 0) throw InputError("reconstruct: refplane_max_object_frames must be >= 0");
  if (!(merge_max_camera_rel > 0)) throw InputError("reconstruct: merge_max_camera_rel must be positive");
  if (!(merge_max_rms_px > 0)) throw InputError("reconstruct: merge_max_rms_px must be positive");
  if (!(reanchor_rms_ratio >= 0 && reanchor_rms_ratio < 1)) throw InputError("reconstruct: reanchor_rms_ratio must be in [0, 1)");
  if (backwards_tolerance_us < 0) throw InputError("reconstruct: backwards_tolerance_us must be >= 0");
  if (max_trajectory_frames < 0) throw InputError("reconstruct: max_trajectory_frames must be >= 0");
  if (!(live_refine_budget_ms >= 0)) throw InputError("reconstruct: live_refine_budget_ms must be >= 0");
}

namespace {
sync::SyncOptions MakeSyncOptions(const config::RigConfig& rig, const ReconstructorOptions& o) {
  sync::SyncOptions s;
  for (const auto& c : rig.cameras) {
    s.cameras.push_back(c.id);
    s.clock_offset_us[c.id] = c.clock_offset_us;
  }
  s.period_us = rig.reconstruct.period_us;
  s.tolerance_us = rig.reconstruct.sync_tolerance_us;
  s.max_buffer_frames = rig.reconstruct.max_buffer_frames;
  s.max_delay_us = o.sync_max_delay_us;
  return s;
}
}  // namespace

Reconstructor::Reconstructor(const config::RigConfig& rig, ReconstructorOptions options, PlanarSolver* planar,
                             RefplaneSolver* refplane, ResultSink* sink, std::function<int64_t()> clock)
    : rig_cfg_(rig),
      options_(options),
      planar_(planar),
      refplane_(refplane),
      sink_(sink),
      clock_(std::move(clock)),
      names_{rig.lcm.channel_prefix, rig.lcm.channel_suffix},
      sync_(MakeSyncOptions(rig, options)) {
  rig_cfg_.Check();
  options_.Check();
  RIGRECON_CHECK(planar_ != nullptr);
  RIGRECON_CHECK(sink_ != nullptr);
  for (const auto& c : rig.cameras) camera_ids_.push_back(c.id);
  object_tags_.insert(rig.tags.object_ids.begin(), rig.tags.object_ids.end());
  static_tags_.insert(rig.tags.world_ids.begin(), rig.tags.world_ids.end());
  if (rig.tags.reference_id) static_tags_.insert(*rig.tags.reference_id);
  if (object_tags_.empty()) throw InputError("reconstruct: tags.object_ids is empty (the planar solver needs them)");
  frames_accepted_.assign(camera_ids_.size(), 0);
  last_frame_utime_.assign(camera_ids_.size(), 0);
  bus::TagFrameLimits limits;
  limits.cameras = rig.CameraIds();
  limits.backwards_tolerance_us = options_.backwards_tolerance_us;
  validator_ = std::make_unique<bus::TagFrameValidator>(limits, names_, clock_);
  if (!refplane_ || !rig.tags.reference_id) last_refplane_status_ = "NOT_CONFIGURED";
  if (options_.async_solve) {
    completion_fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (completion_fd_ < 0) throw InputError(std::string("reconstruct: eventfd: ") + std::strerror(errno));
    async_ = true;
    planar_worker_ = std::make_unique<SolveWorker>("rr-planar");
    refplane_worker_ = std::make_unique<SolveWorker>("rr-refplane");
  }
}

void Reconstructor::Attach(bus::MessageRouter* router) {
  router_ = router;
  router->Add<tag_frame_t>(
      names_.TagsPattern(), [this](const tag_frame_t& f, const bus::ReceiveInfo& i) { OnTagFrame(f, i); },
      validator_->AsValidator());
}

void Reconstructor::Attach(bus::Bus* bus) {
  router_ = &bus->router();
  // Queue of 1000 datagrams (~8 s of 4 cameras at 30 fps, ~2 MB): a slow window does not lose frames.
  bus->Subscribe<tag_frame_t>(
      names_.TagsPattern(), [this](const tag_frame_t& f, const bus::ReceiveInfo& i) { OnTagFrame(f, i); },
      validator_->AsValidator(), 1000);
}

void Reconstructor::OnTagFrame(const tag_frame_t& frame, const bus::ReceiveInfo&) {
  const int k = sync_.CameraIndex(frame.camera_id);
  if (k < 0) return;  // the validator already refuses unknown cameras
  ++frames_accepted_[static_cast<std::size_t>(k)];
  last_frame_utime_[static_cast<std::size_t>(k)] = std::max(last_frame_utime_[static_cast<std::size_t>(k)], frame.utime);
  image_size_[frame.camera_id] = {frame.width, frame.height};
  sync::PointMap points;
  for (const tag_detection_t& d : frame.detections) {
    if (object_tags_.count(d.id) == 0 && static_tags_.count(d.id) == 0) continue;
    for (int c = 0; c < 4; ++c) points[sync::PointId(d.id, c)] = Eigen::Vector2d(d.corners[c][0], d.corners[c][1]);
    points[sync::PointId(d.id, -1)] = Eigen::Vector2d(d.center[0], d.center[1]);
  }
  sync_.Add(frame.camera_id, frame.utime, frame.seq, std::move(points));
  for (sync::SyncedFrame& f : sync_.Poll()) OnSynced(std::move(f));
}

void Reconstructor::OnSynced(sync::SyncedFrame frame) {
  ++stats_.synced_frames;
  history_.push_back(std::move(frame));
  while (static_cast<int>(history_.size()) > rig_cfg_.reconstruct.keyframe_history) {
    history_.pop_front();
  }
  ++since_solve_;
  if (static_cast<int>(history_.size()) >= rig_cfg_.reconstruct.window && since_solve_ >= rig_cfg_.reconstruct.step) {
    since_solve_ = 0;
    SolveWindow();
  }
}

struct Reconstructor::PlanarJob {
  // Prepared on the loop thread.
  io::Observations obs;
  PlanarSolveOptions options;
  std::vector<int64_t> key_utimes;    // µs, rig clock, the keyframes' grid times
  std::vector<std::string> missing;   // cameras without object points in every keyframe
  int64_t window_utime = 0;           // µs, rig clock, newest synchronised frame of the window
  int64_t newest_exposure_utime = 0;  // µs, its newest exposure (latency reference)
  bool after_finish = false;          // solved by Finish(): not a live latency sample
  double prepare_ms = 0, prepare_cpu_ms = 0;
  // Filled by ExecutePlanar.
  PlanarEstimate estimate;
  double execute_ms = 0, execute_cpu_ms = 0;
};

struct Reconstructor::RefplaneJob {
  io::Observations obs;
  std::vector<std::string> reference;
  int reference_id = 0;
  int64_t utime = 0;  // µs, rig clock, newest synchronised frame
  double prepare_ms = 0;
  RefplaneEstimate estimate;
  double execute_ms = 0;
};

Reconstructor::~Reconstructor() {
  if (planar_worker_) planar_worker_->Stop();
  if (refplane_worker_) refplane_worker_->Stop();
  if (completion_fd_ >= 0) close(completion_fd_);
}

void Reconstructor::SolveWindow() {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  const KeyframeSelection sel = SelectKeyframes(history_, rig_cfg_.reconstruct.window, options_.keyframe_min_coverage);
  std::shared_ptr<PlanarJob> job = PreparePlanar(sel);
  job->prepare_ms = WallMs(wall0);  // keyframe selection included
  job->prepare_cpu_ms = ThreadCpuMs() - cpu0;
  std::shared_ptr<RefplaneJob> rjob;
  if (refplane_ && rig_cfg_.tags.reference_id &&
      (last_refplane_utime_ == 0 || Now() - last_refplane_utime_ >= options_.refplane_period_us)) {
    if (async_ && !refplane_worker_->Idle()) {
      ++stats_.refplane_skipped;  // the previous one is still running: try again at the next window
    } else {
      last_refplane_utime_ = Now();
      rjob = PrepareRefplane(sel.indices);
    }
  }
  if (!async_) {
    ExecutePlanar(job.get());
    if (rjob) {
      ExecuteRefplane(rjob.get());
      CompleteRefplane(rjob.get());
    }
    CompletePlanar(job.get());
    return;
  }
  auto notify = [fd = completion_fd_] {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = write(fd, &one, sizeof one);
  };
  if (rjob) {
    refplane_worker_->Post([this, rjob, notify] {
      ExecuteRefplane(rjob.get());
      {
        std::lock_guard<std::mutex> lock(done_mu_);
        refplane_done_.push_back(rjob);
      }
      notify();
    });
  }
  if (planar_worker_->Post([this, job, notify] {
        ExecutePlanar(job.get());
        {
          std::lock_guard<std::mutex> lock(done_mu_);
          planar_done_.push_back(job);
        }
        notify();
      })) {
    ++stats_.windows_superseded;
  }
}

void Reconstructor::PollCompletions() {
  if (!async_ && completion_fd_ < 0) return;
  if (completion_fd_ >= 0) {
    uint64_t count = 0;
    [[maybe_unused]] const ssize_t n = read(completion_fd_, &count, sizeof count);  // non-blocking
  }
  std::vector<std::shared_ptr<PlanarJob>> planar;
  std::vector<std::shared_ptr<RefplaneJob>> refplane;
  {
    std::lock_guard<std::mutex> lock(done_mu_);
    planar.swap(planar_done_);
    refplane.swap(refplane_done_);
  }
  for (auto& r : refplane) CompleteRefplane(r.get());
  for (auto& p : planar) CompletePlanar(p.get());
}

void Reconstructor::WaitForSolves() {
  if (!async_) return;
  planar_worker_->WaitIdle();
  refplane_worker_->WaitIdle();
  PollCompletions();
}

std::shared_ptr<Reconstructor::PlanarJob> Reconstructor::PreparePlanar(const KeyframeSelection& sel) {
  auto job = std::make_shared<PlanarJob>();

  // Observations of the object's tags at the keyframes; per camera only the points seen in every keyframe.
  io::Observations& obs = job->obs;
  for (std::size_t k = 0; k < camera_ids_.size(); ++k) {
    std::optional<std::set<std::string>> common;
    for (int i : sel.indices) {
      std::set<std::string> ids;
      for (const auto& [id, x] : history_[static_cast<std::size_t>(i)].points[k]) {
        if (object_tags_.count(TagOf(id))) ids.insert(id);
      }
      if (!common) {
        common = std::move(ids);
      } else {
        std::set<std::string> both;
        std::set_intersection(common->begin(), common->end(), ids.begin(), ids.end(), std::inserter(both, both.end()));
        common = std::move(both);
      }
      if (common->empty()) break;
    }
    if (!common || common->empty()) {
      job->missing.push_back(camera_ids_[k]);
      continue;
    }
    io::CameraInfo info;
    info.id = camera_ids_[k];
    auto size = image_size_.find(info.id);
    if (size != image_size_.end()) std::tie(info.width, info.height) = size->second;
    obs.cameras.push_back(info);
    for (int i : sel.indices) {
      const sync::SyncedFrame& f = history_[static_cast<std::size_t>(i)];
      io::ObservationFrame of;
      of.utime = f.utime;
      of.camera = info.id;
      for (const std::string& id : *common) of.points[id] = f.points[k].at(id);
      obs.frames.push_back(std::move(of));
    }
  }
  for (int i : sel.indices) job->key_utimes.push_back(history_[static_cast<std::size_t>(i)].utime);
  job->options.refine = rig_cfg_.reconstruct.refine;
  if (async_) job->options.refine_budget_ms = options_.live_refine_budget_ms;
  // Warm start (PlanarSolveOptions::initial): the rig estimate and a pose per keyframe from its cameras. The solver only uses it where the closed form is not degenerate.
  if (options_.warm_start && job->options.refine && !rig_.empty()) {
    PlanarEstimate init;
    init.axis = Eigen::Vector3d::UnitZ();  // the rig frame is an axis frame (continuity.h)
    bool complete = true;
    for (int i : sel.indices) {
      const sync::SyncedFrame& f = history_[static_cast<std::size_t>(i)];
      // From the current rig estimate (the trajectory's poses were computed with the estimate of their time).
      const std::optional<FramePose> pose = PoseFromCameras(rig_, camera_ids_, f.points, f.utime);
      if (!pose) {
        complete = false;
        break;
      }
      init.utimes.push_back(f.utime);
      init.angles.push_back(pose->angle);
      init.t.push_back(pose->t);
    }
    if (complete) {
      for (const auto& [id, c] : rig_.cameras) init.cameras.push_back(c);
      job->options.initial = std::move(init);
    }
  }
  job->window_utime = history_.back().utime;
  job->newest_exposure_utime = history_.back().newest_exposure_utime;
  job->after_finish = finished_;
  return job;
}

// Worker thread when async: touches only the job and the planar solver.
void Reconstructor::ExecutePlanar(PlanarJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  PlanarEstimate& e = job->estimate;
  if (job->obs.cameras.empty()) {
    e.status = -1;
    e.status_name = "NO_OBSERVATIONS";
    e.message = "no camera sees an object point in every keyframe";
  } else {
    e = planar_->Solve(job->obs, job->options);
  }
  if (e.utimes.empty() && e.ok()) e.utimes = job->key_utimes;
  job->execute_ms = WallMs(wall0);
  job->execute_cpu_ms = ThreadCpuMs() - cpu0;
}

void Reconstructor::CompletePlanar(PlanarJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuMs();
  PlanarEstimate e = std::move(job->estimate);
  last_missing_cameras_ = Join(job->missing);
  ++stats_.windows;
  std::string note;
  PlanarEstimate published = e;
  if (e.ok()) {
    ++stats_.windows_ok;
    ToAxisFrame(&e);
    if (e.rms_px > options_.merge_max_rms_px) {
      note = "not merged: reprojection RMS " + std::to_string(e.rms_px) + " px > " +
             std::to_string(options_.merge_max_rms_px);
      published = e;
      if (!rig_.empty()) {
        const RigAlignment al = AlignToRig(e, rig_);
        if (al.ok) published = ApplyAlignment(e, al);
      }
    } else if (rig_.empty()) {
      MergeIntoRig(e, &rig_);
      rig_rms_px_ = e.rms_px;
      ++stats_.windows_merged;
      published = e;
    } else {
      const RigAlignment al = AlignToRig(e, rig_);
      if (!al.ok) {
        ++stats_.windows_not_aligned;
        note = "window not aligned to the rig estimate (" + al.message + "); published in its own gauge";
        published = e;
      } else {
        published = ApplyAlignment(e, al);
        const int n = rig_.windows_merged;
        if (rig_rms_px_ > options_.reanchor_min_rig_rms_px && e.rms_px < options_.reanchor_rms_ratio * rig_rms_px_) {
          // Much better than what the estimate was built from (e.g. the first windows of a run, before the
          // motion spanned the subspace): it replaces the estimate, in the same rig frame.
          const int merged = rig_.windows_merged;
          rig_ = RigModel{};
          MergeIntoRig(published, &rig_);
          rig_.windows_merged = merged + 1;
          rig_rms_px_ = e.rms_px;
          ++stats_.windows_merged;
          ++stats_.reanchored;
          note = "replaced the rig estimate (RMS " + std::to_string(e.rms_px) + " px)";
        } else if (n >= options_.merge_min_windows_for_gate && al.camera_rel_error > options_.merge_max_camera_rel) {
          note = "not merged: cameras differ from the rig estimate by " + std::to_string(al.camera_rel_error);
        } else {
          MergeIntoRig(published, &rig_);
          rig_rms_px_ = (rig_rms_px_ * n + e.rms_px) / (n + 1);
          ++stats_.windows_merged;
        }
      }
    }
    UpdateTrajectory();
    last_ok_window_ = published;
  }
  if (!job->missing.empty()) {
    note += std::string(note.empty() ? "" : "; ") + "cameras without points in every keyframe: " + last_missing_cameras_;
  }
  if (!note.empty()) published.message += std::string(published.message.empty() ? "" : "; ") + note;
  last_planar_status_ = e.status_name;
  last_window_ = published;

  // Unwrapped angle range over the window (keyframe selection quality, MATH C.1).
  double spread = 0;
  if (!published.angles.empty()) {
    double a = published.angles[0], lo = a, hi = a;
    for (std::size_t f = 1; f < published.angles.size(); ++f) {
      a += std::remainder(published.angles[f] - published.angles[f - 1], 2 * M_PI);
      lo = std::min(lo, a);
      hi = std::max(hi, a);
    }
    spread = hi - lo;
  }
  const double solve_ms = job->prepare_ms + job->execute_ms + WallMs(wall0);
  stats_.solve_ms.push_back(solve_ms);
  stats_.solve_cpu_ms.push_back(job->prepare_cpu_ms + job->execute_cpu_ms + ThreadCpuMs() - cpu0);
  solve_ms_.Add(solve_ms);
  const double latency_ms = static_cast<double>(Now() - job->newest_exposure_utime) / 1000.0;
  if (!job->after_finish) {  // the window Finish() solves after the input ended is no live result
    latency_ms_.Add(latency_ms);
    stats_.latency_ms.Add(latency_ms);
  }
  sink_->OnPlanar(ToMessage(published, job->window_utime, spread, latency_ms, options_.deterministic ? 0.0 : solve_ms));
}

void Reconstructor::UpdateTrajectory() {
  for (const sync::SyncedFrame& f : history_) {
    if (f.utime <= trajectory_until_) continue;
    trajectory_until_ = f.utime;
    auto pose = PoseFromCameras(rig_, camera_ids_, f.points, f.utime);
    if (!pose) continue;
    traj_sq_sum_ += pose->rms_px * pose->rms_px * pose->num_points;
    traj_obs_ += pose->num_points;
    trajectory_.push_back(*pose);
    if (options_.max_trajectory_frames > 0 && static_cast<int64_t>(trajectory_.size()) > 2 * options_.max_trajectory_frames) {
      trajectory_.erase(trajectory_.begin(), trajectory_.end() - options_.max_trajectory_frames);
    }
  }
}

std::shared_ptr<Reconstructor::RefplaneJob> Reconstructor::PrepareRefplane(const std::vector<int>& keyframes) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto job = std::make_shared<RefplaneJob>();
  const int ref = *rig_cfg_.tags.reference_id;
  std::vector<std::string>& reference = job->reference;
  for (int c = 0; c < 4; ++c) reference.push_back(sync::PointId(ref, c));
  // Object points at a few keyframes spread over the window (distinct 3-D points "<id>@<utime>").
  std::vector<int> object_frames;
  const int n = static_cast<int>(keyframes.size());
  const int m = std::min(n, options_.refplane_max_object_frames);
  for (int j = 0; j < m; ++j) object_frames.push_back(keyframes[static_cast<std::size_t>(m == 1 ? n - 1 : j * (n - 1) / (m - 1))]);
  io::Observations& obs = job->obs;
  for (std::size_t k = 0; k < camera_ids_.size(); ++k) {
    // Static tags: mean over the keyframes that see them.
    std::map<std::string, std::pair<Eigen::Vector2d, int>> sum;
    for (int i : keyframes) {
      for (const auto& [id, x] : history_[static_cast<std::size_t>(i)].points[k]) {
        if (!static_tags_.count(TagOf(id))) continue;
        auto& s = sum[id];
        if (s.second == 0) s.first.setZero();
        s.first += x;
        ++s.second;
      }
    }
    io::ObservationFrame view;
    view.camera = camera_ids_[k];
    view.utime = history_.back().utime;
    for (const auto& [id, s] : sum) view.points[id] = s.first / s.second;
    bool has_reference = true;
    for (const auto& r : reference) has_reference = has_reference && view.points.count(r);
    if (!has_reference) continue;
    for (int i : object_frames) {
      const sync::SyncedFrame& f = history_[static_cast<std::size_t>(i)];
      for (const auto& [id, x] : f.points[k]) {
        if (object_tags_.count(TagOf(id))) view.points[id + "@" + std::to_string(f.utime)] = x;
      }
    }
    io::CameraInfo info;
    info.id = view.camera;
    auto size = image_size_.find(info.id);
    if (size != image_size_.end()) std::tie(info.width, info.height) = size->second;
    obs.cameras.push_back(info);
    obs.frames.push_back(std::move(view));
  }
  job->reference_id = ref;
  job->utime = history_.back().utime;
  job->prepare_ms = WallMs(wall0);
  return job;
}

// Worker thread when async: touches only the job and the reference-plane solver.
void Reconstructor::ExecuteRefplane(RefplaneJob* job) {
  const auto wall0 = std::chrono::steady_clock::now();
  RefplaneEstimate& r = job->estimate;
  const io::Observations& obs = job->obs;
  if (obs.frames.size() < 2) {
    r.status = -1;
    r.status_name = "NOT_ENOUGH_VIEWS";
    r.message = std::to_string(obs.frames.size()) + " camera(s) see the reference tag " +
                std::to_string(job->reference_id) + "; need 2";
  } else {
    r = refplane_->Solve(obs, job->reference);
  }
  job->execute_ms = WallMs(wall0);
}

void Reconstructor::CompleteRefplane(RefplaneJob* job) {
  const RefplaneEstimate& r = job->estimate;
  ++stats_.refplane_solves;
  if (r.ok()) ++stats_.refplane_ok;
  stats_.refplane_ms.push_back(job->prepare_ms + job->execute_ms);
  last_refplane_status_ = r.status_name;

  refplane_t msg{};
  msg.utime = job->utime;
  msg.seq = refplane_seq_++;
  msg.status = r.status;
  msg.status_name = r.status_name;
  msg.message = r.message;
  msg.frame_kind = r.frame_kind;
  for (const auto& [id, x] : r.points) {
    msg.point_ids.push_back(id);
    msg.points.push_back({x.x(), x.y(), x.z()});
  }
  msg.num_points = static_cast<int32_t>(msg.point_ids.size());
  for (const RefplaneView& v : r.views) {
    refplane_view_t rv{};
    rv.utime = v.utime;
    rv.seq = msg.seq;
    rv.camera_id = v.camera;
    for (int i = 0; i < 3; ++i) rv.center[i] = v.center(i);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) rv.P[i][j] = v.P(i, j);
    }
    msg.views.push_back(rv);
  }
  msg.num_views = static_cast<int32_t>(msg.views.size());
  msg.singular_value_ratio = r.singular_value_ratio;
  msg.rms_px = r.rms_px;
  msg.excluded_ids = r.excluded_points;
  msg.num_excluded = static_cast<int32_t>(msg.excluded_ids.size());
  msg.solve_time_ms = options_.deterministic ? 0.0 : r.solve_time_ms;
  sink_->OnRefplane(msg);
}

planar_motion_t Reconstructor::ToMessage(const PlanarEstimate& e, int64_t utime, double spread, double latency_ms,
                                         double solve_ms) {
  planar_motion_t m{};
  m.utime = utime;
  m.seq = planar_seq_++;
  m.status = e.status;
  m.status_name = e.status_name;
  m.message = e.message;
  m.ambiguities = Join(e.ambiguities);
  const bool has_frames = e.angles.size() == e.utimes.size() && e.t.size() == e.utimes.size();
  if (has_frames) {
    for (std::size_t f = 0; f < e.utimes.size(); ++f) {
      m.frame_utimes.push_back(e.utimes[f]);
      m.angle.push_back(e.angles[f]);
      m.t.push_back({e.t[f].x(), e.t[f].y()});
    }
  }
  m.num_frames = static_cast<int32_t>(m.frame_utimes.size());
  for (int i = 0; i < 3; ++i) {
    m.axis[i] = e.axis(i);
    for (int j = 0; j < 2; ++j) m.plane_basis[i][j] = e.plane_basis(i, j);
  }
  // Cameras: the accumulated rig estimate when this window was merged into it, else the window's own.
  std::vector<PlanarCamera> cams;
  if (e.ok() && !rig_.empty()) {
    for (const auto& [id, c] : rig_.cameras) cams.push_back(c);
  } else {
    cams = e.cameras;
  }
  for (const PlanarCamera& c : cams) {
    affine_camera_t a{};
    a.utime = m.utime;
    a.seq = m.seq;
    a.camera_id = c.id;
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 4; ++j) a.P[i][j] = c.P(i, j);
    }
    a.rho = c.rho;
    for (const auto& [id, s] : c.points) {
      a.point_ids.push_back(id);
      a.points.push_back({s.x(), s.y(), s.z()});
    }
    a.num_points = static_cast<int32_t>(a.point_ids.size());
    m.cameras.push_back(std::move(a));
  }
  m.num_cameras = static_cast<int32_t>(m.cameras.size());
  m.rms_px = e.rms_px;
  m.rms_closed_form_px = e.rms_closed_form_px;
  m.singular_values = e.singular_values;
  m.num_singular_values = static_cast<int32_t>(m.singular_values.size());
  m.trig_conditioning = e.trig_conditioning;
  m.angle_spread = spread;
  m.solve_time_ms = solve_ms;
  m.latency_ms = latency_ms;
  return m;
}

std::string Reconstructor::state() const {
  if (finished_) return "stopping";
  if (stats_.windows == 0) return "waiting";
  if (last_planar_status_ != "OK" || !last_missing_cameras_.empty()) return "degraded";
  return "running";
}

reconstruct_status_t Reconstructor::MakeStatus(const std::string& st) {
  reconstruct_status_t s{};
  s.utime = Now();
  s.seq = status_seq_++;
  s.state = st;
  s.camera_ids = camera_ids_;
  s.num_cameras = static_cast<int32_t>(camera_ids_.size());
  s.frames_accepted = frames_accepted_;
  s.last_frame_utime = last_frame_utime_;
  int64_t accepted = 0;
  for (int64_t a : frames_accepted_) accepted += a;
  s.accepted = accepted;
  if (router_) {
    for (const auto& [name, count] : router_->counters().Snapshot(false)) {
      s.reject_reasons.push_back(name);
      s.reject_counts.push_back(count);
    }
  }
  int64_t too_late = 0, duplicates = 0;
  for (std::size_t k = 0; k < camera_ids_.size(); ++k) {
    too_late += sync_.stats(static_cast<int>(k)).too_late;
    duplicates += sync_.stats(static_cast<int>(k)).duplicates;
  }
  if (too_late > 0) {
    s.reject_reasons.push_back("sync_too_late");
    s.reject_counts.push_back(too_late);
  }
  if (duplicates > 0) {
    s.reject_reasons.push_back("sync_duplicate");
    s.reject_counts.push_back(duplicates);
  }
  s.num_reject_reasons = static_cast<int32_t>(s.reject_reasons.size());
  s.window_fill = static_cast<int32_t>(std::min<std::size_t>(history_.size(), static_cast<std::size_t>(rig_cfg_.reconstruct.window)));
  s.window_size = rig_cfg_.reconstruct.window;
  s.windows_solved = stats_.windows_ok;
  s.windows_failed = stats_.windows - stats_.windows_ok;
  s.last_planar_status = last_planar_status_;
  s.last_refplane_status = last_refplane_status_;
  s.solve_ms_p50 = options_.deterministic ? 0.0f : static_cast<float>(solve_ms_.Percentile(50));
  s.solve_ms_p99 = options_.deterministic ? 0.0f : static_cast<float>(solve_ms_.Percentile(99));
  s.latency_ms_p50 = static_cast<float>(latency_ms_.Percentile(50));
  s.latency_ms_p99 = static_cast<float>(latency_ms_.Percentile(99));
  return s;
}

void Reconstructor::Tick() {
  if (async_) PollCompletions();
  const int64_t now = Now();
  if (now <= 0) return;
  if (next_status_utime_ == 0) next_status_utime_ = now + options_.status_period_us;
  if (now < next_status_utime_) return;
  next_status_utime_ += options_.status_period_us;
  if (next_status_utime_ <= now) next_status_utime_ = now + options_.status_period_us;
  sink_->OnStatus(MakeStatus(state()));
}

void Reconstructor::Finish(bool solve_pending) {
  if (finished_) return;
  if (async_) {
    // Results of solves already running are still published; a waiting window is solved only if asked.
    if (solve_pending) {
      planar_worker_->WaitIdle();
      refplane_worker_->WaitIdle();
    }
    planar_worker_->Stop();
    refplane_worker_->Stop();
    PollCompletions();
    async_ = false;  // from here on every solve runs inline
  }
  finished_ = true;
  if (!solve_pending) {
    sink_->OnStatus(MakeStatus("stopping"));
    return;
  }
  for (sync::SyncedFrame& f : sync_.Flush()) OnSynced(std::move(f));
  if (since_solve_ > 0 && static_cast<int>(history_.size()) >= rig_cfg_.reconstruct.window) {
    since_solve_ = 0;
    SolveWindow();
  }
  sink_->OnStatus(MakeStatus("stopping"));
}

PlanarEstimate Reconstructor::RigEstimate() const {
  PlanarEstimate e;
  if (rig_.empty()) {
    if (last_window_) {
      e.status = last_window_->status;
      e.status_name = last_window_->status_name;
      e.message = last_window_->message;
    } else {
      e.status = -1;
      e.status_name = "NO_WINDOW";
      e.message = "no window was solved (" + std::to_string(stats_.synced_frames) + " synchronised frames, window " +
                  std::to_string(rig_cfg_.reconstruct.window) + ")";
    }
    return e;
  }
  e.status = 0;
  e.status_name = "OK";
  e.message = std::to_string(rig_.windows_merged) + " windows merged of " + std::to_string(stats_.windows) +
              " solved; trajectory from the accumulated cameras";
  if (last_ok_window_) {
    e.ambiguities = last_ok_window_->ambiguities;
    e.rms_closed_form_px = last_ok_window_->rms_closed_form_px;
    e.singular_values = last_ok_window_->singular_values;
    e.trig_conditioning = last_ok_window_->trig_conditioning;
    e.dropped_points = last_ok_window_->dropped_points;
  }
  for (const FramePose& p : trajectory_) {
    e.utimes.push_back(p.utime);
    e.angles.push_back(p.angle);
    e.t.push_back(p.t);
  }
  for (const auto& [id, c] : rig_.cameras) e.cameras.push_back(c);
  e.rms_px = traj_obs_ > 0 ? std::sqrt(traj_sq_sum_ / static_cast<double>(traj_obs_)) : 0.0;
  double total = 0;
  for (double ms : stats_.solve_ms) total += ms;
  e.solve_time_ms = total;
  return e;
}

std::string PlanarResultJson(const PlanarEstimate& e, bool zero_times) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["format"] = "rigrecon.planar_result/1";
  j["status"] = e.status_name;
  j["message"] = e.message;
  j["ambiguities"] = e.ambiguities;
  j["axis"] = {e.axis.x(), e.axis.y(), e.axis.z()};
  j["plane_basis"] = Json::array();
  for (int i = 0; i < 3; ++i) j["plane_basis"].push_back({e.plane_basis(i, 0), e.plane_basis(i, 1)});
  j["frames"] = Json::array();
  for (std::size_t f = 0; f < e.utimes.size() && f < e.angles.size() && f < e.t.size(); ++f) {
    j["frames"].push_back({{"utime", e.utimes[f]}, {"angle", e.angles[f]}, {"t", {e.t[f].x(), e.t[f].y()}}});
  }
  j["cameras"] = Json::array();
  for (const PlanarCamera& c : e.cameras) {
    Json cj;
    cj["id"] = c.id;
    cj["P"] = Json::array();
    for (int r = 0; r < 2; ++r) cj["P"].push_back({c.P(r, 0), c.P(r, 1), c.P(r, 2), c.P(r, 3)});
    cj["rho"] = c.rho;
    cj["points"] = Json::object();
    for (const auto& [id, s] : c.points) cj["points"][id] = {s.x(), s.y(), s.z()};
    j["cameras"].push_back(cj);
  }
  j["rms_px"] = e.rms_px;
  j["rms_closed_form_px"] = e.rms_closed_form_px;
  j["singular_values"] = e.singular_values;
  j["trig_conditioning"] = e.trig_conditioning;
  j["dropped_points"] = e.dropped_points;
  j["solve_time_ms"] = zero_times ? 0.0 : e.solve_time_ms;
  return io::DumpJson(j, 1) + "\n";
}

}  // namespace rigrecon::reconstruct
