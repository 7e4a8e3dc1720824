#include "reconstruct/clock_estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <sstream>
#include <utility>

#include "common/check.h"

namespace rigrecon::reconstruct {
namespace {

constexpr std::size_t kIntervals = 15;  // frame intervals whose median is a camera's period
constexpr std::size_t kMinIntervals = 5;
constexpr int64_t kMaxJumpSeqStep = 10;

// The tag of a point id "<tag>:<k>" (sync::PointId); -1 if it is none.
int TagOfPoint(const std::string& id) {
  const std::size_t colon = id.find(':');
  if (colon == 0 || colon == std::string::npos) return -1;
  int tag = 0;
  for (std::size_t i = 0; i < colon; ++i) {
    if (id[i] < '0' || id[i] > '9' || tag > 100'000'000) return -1;
    tag = tag * 10 + (id[i] - '0');
  }
  return tag;
}

double Median(std::deque<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string Us(double us) {
  std::ostringstream os;
  os.precision(1);
  os << std::fixed << us << " us";
  return os.str();
}

}  // namespace

ClockEstimator::ClockEstimator(const config::ClockEstimationConfig& cfg, std::vector<std::string> camera_ids,
                               const std::vector<int64_t>& offsets_us, std::set<int> object_tags)
    : cfg_(cfg), object_tags_(std::move(object_tags)), configured_(offsets_us) {
  RIGRECON_CHECK(camera_ids.size() == offsets_us.size());
  cams_.resize(camera_ids.size());
  for (std::size_t k = 0; k < cams_.size(); ++k) cams_[k].id = std::move(camera_ids[k]);
  Reset();
}

void ClockEstimator::Reset() {
  for (std::size_t k = 0; k < cams_.size(); ++k) {
    ClockCameraState s;
    s.id = cams_[k].id;
    s.offset_us = configured_[k];
    s.jumps = cams_[k].jumps;  // counters continue
    cams_[k] = s;
  }
  streams_.resize(cams_.size());
  for (auto& s : streams_) {
    const int64_t generation = s.generation + 1;  // a job of the old timeline completes as stale
    s = Stream{};
    s.generation = generation;
  }
  state_ = cfg_.estimate ? "collecting" : "disabled";
  verified_ = false;
  newest_rig_utime_ = 0;
  next_due_utime_ = 0;
  in_flight_ = false;
}

void ClockEstimator::DropSamples(int k) {
  Stream& s = streams_[static_cast<std::size_t>(k)];
  s.frames.clear();
  s.intervals.clear();
  ++s.generation;
}

std::optional<int64_t> ClockEstimator::Observe(int k, int64_t camera_utime, int64_t seq, const sync::PointMap& points) {
  if (!cfg_.estimate || k < 0 || k >= static_cast<int>(cams_.size())) return std::nullopt;
  const auto kk = static_cast<std::size_t>(k);
  Stream& s = streams_[kk];
  ClockCameraState& cam = cams_[kk];
  std::optional<int64_t> moved;
  if (s.have_last) {
    // Older in time and in seq: out of order or a duplicate, not a sample of this stream.
    if (seq <= s.last_seq && camera_utime <= s.last_utime) return std::nullopt;
    if (seq <= s.last_seq) {
      // The daemon restarted: its clock may be another one now. Re-estimate from the new samples.
      DropSamples(k);
      ++cam.jumps;
      ++jumps_;
      cam.state = "jump";
      state_ = "jump";
    } else {
      const int64_t ds = seq - s.last_seq;
      const double dt = static_cast<double>(camera_utime - s.last_utime);
      if (s.intervals.size() >= kMinIntervals && ds <= kMaxJumpSeqStep) {
        const double step = dt - static_cast<double>(ds) * Median(s.intervals);
        if (std::abs(step) > cfg_.jump_threshold_us) {
          // A clock step of `step` µs: move the offset with it at once, re-estimate from the new samples.
          DropSamples(k);
          ++cam.jumps;
          ++jumps_;
          cam.offset_us += static_cast<int64_t>(std::llround(step));
          cam.offset_us = std::clamp(cam.offset_us, -sync::SyncOptions::kMaxClockOffsetUs,
                                     sync::SyncOptions::kMaxClockOffsetUs);
          cam.offset_std_us = -1;
          cam.state = "jump";
          state_ = "jump";
          moved = cam.offset_us;
        }
      }
      if (!moved) {
        s.intervals.push_back(dt / static_cast<double>(ds));
        if (s.intervals.size() > kIntervals) s.intervals.pop_front();
      }
    }
  }
  s.have_last = true;
  s.last_utime = camera_utime;
  s.last_seq = seq;

  if (s.frames.empty() || camera_utime > s.frames.back().utime) s.frames.push_back({camera_utime, seq, points});
  while (!s.frames.empty() && s.frames.front().utime < camera_utime - cfg_.history_us) s.frames.pop_front();

  newest_rig_utime_ = std::max(newest_rig_utime_, camera_utime - cam.offset_us);
  if (next_due_utime_ == 0) next_due_utime_ = newest_rig_utime_ + cfg_.min_history_us;
  // A camera that jumped is re-estimated as soon as it has min_history_us of new samples, not a verified period
  // later.
  if (cam.state == "jump" && s.frames.size() == 1)
    next_due_utime_ = std::min(next_due_utime_, newest_rig_utime_ + cfg_.min_history_us + cfg_.period_us);
  return moved;
}

bool ClockEstimator::Due() const {
  return cfg_.estimate && !in_flight_ && next_due_utime_ != 0 && newest_rig_utime_ >= next_due_utime_;
}

std::shared_ptr<ClockJob> ClockEstimator::Prepare() {
  // Once the offsets in use are verified and no camera is re-estimating after a jump, estimates only watch for
  // drift: every verified_period_us instead of period_us (docs/math.md §D.5 "Schedule").
  const bool settled = verified_ && state_ != "jump";
  next_due_utime_ = newest_rig_utime_ + (settled ? cfg_.verified_period_us : cfg_.period_us);
  auto job = std::make_shared<ClockJob>();
  for (std::size_t k = 0; k < cams_.size(); ++k) {
    const Stream& s = streams_[k];
    if (s.frames.size() < 2 || s.frames.back().utime - s.frames.front().utime < cfg_.min_history_us) continue;
    // At most max_points tracks, spread over the tags (one tag's points are coplanar, and coplanar points
    // span only 4 of the 5 dimensions in one camera, docs/math.md §D.4): round-robin over the tags, longest
    // tag first; within a tag longest track first (ties: point id order).
    std::map<std::string, int> count;
    for (const Frame& f : s.frames) {
      for (const auto& [id, uv] : f.points) {
        if (object_tags_.count(TagOfPoint(id)) != 0 && uv.allFinite()) ++count[id];
      }
    }
    std::map<int, std::vector<std::pair<int, std::string>>> by_tag;  // tag -> (-samples, id), sorted below
    // Tracks seen in under a third of the frames are left out: short tracks carry little timing and their
    // 5 functions can be nearly dependent over a short stretch (the estimator then fails as rank deficient).
    const int min_samples = std::max<int>(8, static_cast<int>(s.frames.size() / 3));
    for (const auto& [id, n] : count) {
      if (n >= min_samples) by_tag[TagOfPoint(id)].emplace_back(-n, id);
    }
    std::vector<std::vector<std::pair<int, std::string>>> tags;
    for (auto& [tag, v] : by_tag) {
      std::sort(v.begin(), v.end());
      tags.push_back(std::move(v));
    }
    if (tags.empty()) continue;
    std::stable_sort(tags.begin(), tags.end(), [](const auto& a, const auto& b) { return a.front().first < b.front().first; });
    std::vector<std::pair<int, std::string>> order;
    for (std::size_t rank = 0; order.size() < static_cast<std::size_t>(cfg_.max_points); ++rank) {
      bool any = false;
      for (const auto& v : tags) {
        if (rank >= v.size() || order.size() >= static_cast<std::size_t>(cfg_.max_points)) continue;
        order.push_back(v[rank]);
        any = true;
      }
      if (!any) break;
    }
    timesync::CameraTracks tracks;
    tracks.id = cams_[k].id;
    const int64_t offset = cams_[k].offset_us;
    for (const auto& [negative_count, id] : order) {
      timesync::PointTrack track;
      track.id = id;
      for (const Frame& f : s.frames) {
        const auto it = f.points.find(id);
        if (it != f.points.end() && it->second.allFinite()) track.samples.push_back({f.utime - offset, it->second.x(), it->second.y()});
      }
      tracks.points.push_back(std::move(track));
    }
    job->problem.cameras.push_back(std::move(tracks));
    job->cameras.push_back(static_cast<int>(k));
    job->offsets_us.push_back(offset);
    job->generation.push_back(s.generation);
  }
  if (job->cameras.size() < 2) {
    next_due_utime_ = newest_rig_utime_ + cfg_.period_us / 4;  // soon again: a camera may just be short of data
    return nullptr;
  }
  job->options.max_offset_us = cfg_.max_offset_us;
  job->options.Check();
  in_flight_ = true;
  return job;
}

std::vector<ClockEstimator::RawFrame> ClockEstimator::History() const {
  std::vector<RawFrame> out;
  for (std::size_t k = 0; k < streams_.size(); ++k) {
    for (const Frame& f : streams_[k].frames) out.push_back({static_cast<int>(k), f.utime, f.seq, &f.points});
  }
  auto rig_time = [this](const RawFrame& f) { return f.camera_utime - cams_[static_cast<std::size_t>(f.camera)].offset_us; };
  std::stable_sort(out.begin(), out.end(), [&](const RawFrame& a, const RawFrame& b) {
    return rig_time(a) != rig_time(b) ? rig_time(a) < rig_time(b) : a.camera < b.camera;
  });
  return out;
}

void ClockEstimator::Execute(ClockJob* job) {
  auto cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_ms();
  if (job->from_tracks) {
    EstimateClockJobFromTracks(job);  // the live start (docs/math.md §D.5)
  } else if (job->perspective) {
    RefineClockJobInPerspective(job);  // against the service's motion (docs/math.md §D.5)
  } else {
    timesync::EstimateTimeOffsets(job->problem, job->options, &job->summary);  // the subspace estimate (§D.2)
  }
  job->execute_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  job->execute_cpu_ms = cpu_ms() - cpu0;
}

ClockDecision ClockEstimator::Complete(const ClockJob& job, bool deterministic) {
  in_flight_ = false;
  ClockDecision d;
  ++estimates_;
  estimate_ms_.Add(deterministic ? 0.0 : job.execute_ms);
  all_estimate_ms_.push_back(job.execute_ms);
  all_estimate_cpu_ms_.push_back(job.execute_cpu_ms);
  if (job.perspective || job.from_tracks) all_perspective_ms_.push_back(job.summary.total_ms);
  for (std::size_t i = 0; i < job.cameras.size(); ++i) {
    if (streams_[static_cast<std::size_t>(job.cameras[i])].generation != job.generation[i]) {
      d.note = "clock offsets: estimate discarded (a camera's clock jumped while it ran)";
      return d;
    }
  }
  const timesync::TimeOffsetSummary& sum = job.summary;
  last_status_ = timesync::StatusName(sum.status);
  last_message_ = sum.message;
  // The latest estimate per camera, absolute (camera clock minus rig clock), applied or not.
  double max_std = 0, max_change = 0;
  bool significant = false;  // some correction exceeds apply_min_change_us and twice its std
  for (std::size_t i = 0; i < job.cameras.size() && i < sum.cameras.size(); ++i) {
    ClockCameraState& cam = cams_[static_cast<std::size_t>(job.cameras[i])];
    const timesync::CameraTimeOffset& e = sum.cameras[i];
    const bool finite = std::isfinite(e.offset_us) && std::isfinite(e.std_us);
    cam.estimate_us = finite ? static_cast<double>(job.offsets_us[i]) + e.offset_us : 0.0;
    cam.estimate_std_us = finite ? e.std_us : -1.0;
    if (i > 0) {
      max_std = std::max(max_std, finite ? e.std_us : HUGE_VAL);
      max_change = std::max(max_change, finite ? std::abs(e.offset_us) : HUGE_VAL);
      significant = significant || (finite && std::abs(e.offset_us) > std::max(cfg_.apply_min_change_us, 2 * e.std_us));
    }
  }
  if (!sum.IsOk()) {
    state_ = sum.status == timesync::TimeOffsetStatus::kOffsetsUnobservable ? "unobservable" : "failed";
    d.note = "clock offsets not applied: " + sum.BriefReport();
    return d;
  }
  if (!(max_std < cfg_.apply_max_std_us)) {
    state_ = "uncertain";
    d.note = "clock offsets not applied: a std of " + Us(max_std) + " is not below reconstruct.clock.apply_max_std_us";
    return d;
  }
  const bool apply = significant;
  verified_ = true;
  for (std::size_t i = 0; i < job.cameras.size(); ++i) {
    const int k = job.cameras[i];
    ClockCameraState& cam = cams_[static_cast<std::size_t>(k)];
    cam.offset_std_us = i == 0 ? 0.0 : sum.cameras[i].std_us;
    cam.state = i == 0 ? "reference" : "estimated";
    if (apply && i > 0) {
      cam.offset_us = std::clamp(job.offsets_us[i] + static_cast<int64_t>(std::llround(sum.cameras[i].offset_us)),
                                 -sync::SyncOptions::kMaxClockOffsetUs, sync::SyncOptions::kMaxClockOffsetUs);
      d.new_offsets.emplace_back(k, cam.offset_us);
    }
  }
  bool any_jump = false;
  for (const auto& c : cams_) any_jump = any_jump || c.state == "jump";
  state_ = any_jump ? "jump" : "applied";
  if (apply) {
    ++applied_;
    d.restart = max_change >= cfg_.restart_min_change_us;
    d.note = "clock offsets applied (largest change " + Us(max_change) + (d.restart ? ", restarting the reconstruction" : "") +
             "): " + sum.BriefReport();
  }
  return d;
}

void AddClockOffsets(const ClockEstimator& clocks, planar::PlanarResult* result) {
  const ClockCameraState* first = nullptr;
  for (const ClockCameraState& c : clocks.cameras()) {
    if (c.offset_std_us < 0) continue;  // still the configured value
    if (first == nullptr) first = &c;
    result->clock_offsets[c.id] = {static_cast<double>(c.offset_us - first->offset_us), c.offset_std_us};
  }
}

void AddClockReport(const ClockEstimator& clocks, StatusReport* r) {
  r->clock_state = clocks.state();
  r->clock_status = clocks.last_status();
  r->clock_message = clocks.last_message();
  r->clock_offset_us.clear();
  r->clock_offset_std_us.clear();
  r->clock_estimate_us.clear();
  r->clock_estimate_std_us.clear();
  r->clock_camera_state.clear();
  for (const ClockCameraState& c : clocks.cameras()) {
    r->clock_offset_us.push_back(static_cast<double>(c.offset_us));
    r->clock_offset_std_us.push_back(c.offset_std_us);
    r->clock_estimate_us.push_back(c.estimate_us);
    r->clock_estimate_std_us.push_back(c.estimate_std_us);
    r->clock_camera_state.push_back(c.state);
  }
  r->clock_estimates = clocks.estimates();
  r->clock_applied = clocks.applied();
  r->clock_jumps = clocks.jumps();
  r->clock_estimate_ms_p50 = clocks.estimate_ms().Percentile(50);
  r->clock_estimate_ms_p99 = clocks.estimate_ms().Percentile(99);
}

}  // namespace rigrecon::reconstruct
