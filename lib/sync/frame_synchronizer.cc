#include "sync/frame_synchronizer.h"

#include <algorithm>
#include <limits>

#include "common/check.h"

namespace rigrecon::sync {

std::string PointId(int tag_id, int k) {
  return std::to_string(tag_id) + ":" + (k < 0 ? std::string("c") : std::to_string(k));
}

PointMap PointsOfFrame(const tag_frame_t& frame) {
  PointMap points;
  for (const tag_detection_t& d : frame.detections) {
    for (int k = 0; k < 4; ++k) points[PointId(d.id, k)] = Eigen::Vector2d(d.corners[k][0], d.corners[k][1]);
    points[PointId(d.id, -1)] = Eigen::Vector2d(d.center[0], d.center[1]);
  }
  return points;
}

void SyncOptions::Check() const {
  if (cameras.empty()) throw InputError("sync: no cameras configured");
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    for (std::size_t j = i + 1; j < cameras.size(); ++j) {
      if (cameras[i] == cameras[j]) throw InputError("sync: camera '" + cameras[i] + "' configured twice");
    }
  }
  // Bounds (SECURITY.md "Configuration"): a grid finer than any camera's frame rate only multiplies the work
  // (period 1 µs emitted 33 333 grid times per frame), and offsets/tolerances beyond these are no clock.
  if (period_us < kMinPeriodUs || period_us > kMaxPeriodUs) {
    throw InputError("sync: period_us must be in " + std::to_string(kMinPeriodUs) + ".." + std::to_string(kMaxPeriodUs));
  }
  if (tolerance_us <= 0 || tolerance_us > kMaxPeriodUs) {
    throw InputError("sync: tolerance_us must be in 1.." + std::to_string(kMaxPeriodUs));
  }
  if (max_delay_us > kMaxPeriodUs) throw InputError("sync: max_delay_us must be <= " + std::to_string(kMaxPeriodUs));
  for (const auto& [id, offset] : clock_offset_us) {
    if (offset < -kMaxClockOffsetUs || offset > kMaxClockOffsetUs) {
      throw InputError("sync: clock_offset_us of '" + id + "' must be within +-" + std::to_string(kMaxClockOffsetUs) +
                       " us (one day)");
    }
  }
  if (max_offset_wait_us < 0 || max_offset_wait_us > kMaxPeriodUs)
    throw InputError("sync: max_offset_wait_us must be in 0.." + std::to_string(kMaxPeriodUs));
  if (max_buffer_frames < 2 || max_buffer_frames > 100000) throw InputError("sync: max_buffer_frames must be in 2..100000");
}

FrameSynchronizer::FrameSynchronizer(SyncOptions options) : options_(std::move(options)) {
  options_.Check();
  if (options_.max_delay_us < 0) options_.max_delay_us = options_.tolerance_us + options_.period_us;
  for (const std::string& id : options_.cameras) {
    Camera c;
    c.id = id;
    auto it = options_.clock_offset_us.find(id);
    if (it != options_.clock_offset_us.end()) c.offset_us = it->second;
    cams_.push_back(std::move(c));
  }
  UpdateOffsetWait();
}

void FrameSynchronizer::UpdateOffsetWait() {
  if (cams_.empty()) return;
  int64_t lo = cams_.front().offset_us, hi = lo;
  for (const Camera& c : cams_) lo = std::min(lo, c.offset_us), hi = std::max(hi, c.offset_us);
  offset_wait_us_ = std::min(hi - lo, options_.max_offset_wait_us);  // offsets are within +-1 day: no overflow
}

int FrameSynchronizer::CameraIndex(const std::string& camera) const {
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    if (cams_[i].id == camera) return static_cast<int>(i);
  }
  return -1;
}

int64_t FrameSynchronizer::GridCeil(int64_t utime) const {
  const int64_t p = options_.period_us;
  int64_t q = utime / p;
  if (q * p < utime) ++q;
  return q * p;
}

FrameSynchronizer::AddResult FrameSynchronizer::Add(const std::string& camera, int64_t camera_utime, int64_t seq,
                                                    PointMap points) {
  const int index = CameraIndex(camera);
  if (index < 0) return AddResult::kUnknownCamera;
  Camera& cam = cams_[static_cast<std::size_t>(index)];
  // Times beyond +-2^62 µs (146 000 years) are no exposure time; refusing them keeps every sum below in range.
  if (camera_utime > SyncOptions::kMaxUtime || camera_utime < -SyncOptions::kMaxUtime) {
    ++cam.stats.too_late;
    return AddResult::kTooLate;
  }
  const int64_t utime = camera_utime - cam.offset_us;
  if (!started_ || (emitted_ == 0 && skipped_empty_ == 0 && GridCeil(utime) < next_t_)) {
    // Until the first grid time is emitted, the grid starts at the earliest frame seen (independent of the
    // arrival order).
    started_ = true;
    next_t_ = GridCeil(utime);
  }
  if (started_ && utime < next_t_ - options_.tolerance_us) {
    ++cam.stats.too_late;
    return AddResult::kTooLate;
  }
  if (started_ && utime < next_t_ - options_.period_us) ++cam.stats.late;

  auto pos = std::lower_bound(cam.frames.begin(), cam.frames.end(), utime,
                              [](const Frame& f, int64_t u) { return f.utime < u; });
  if (pos != cam.frames.end() && pos->utime == utime) {
    ++cam.stats.duplicates;
    return AddResult::kDuplicate;
  }
  Frame frame{utime, seq, cam.session, std::move(points)};
  if (pos == cam.frames.end() && (cam.frames.empty() || utime > cam.frames.back().utime)) {
    // Newest in time: the seq tells restarts and drops apart.
    if (cam.last_seq >= 0) {
      if (seq <= cam.last_seq) {
        ++cam.stats.seq_restarts;
        frame.session = ++cam.session;
      } else if (seq > cam.last_seq + 1) {
        cam.stats.seq_gaps += seq - cam.last_seq - 1;
      }
    }
    cam.last_seq = seq;
  } else {
    // Out of order: it belongs to the session of the frame before it in time.
    ++cam.stats.out_of_order;
    if (pos != cam.frames.begin()) frame.session = std::prev(pos)->session;
  }
  cam.frames.insert(pos, std::move(frame));
  while (static_cast<int>(cam.frames.size()) > options_.max_buffer_frames) {
    cam.frames.pop_front();
    ++cam.stats.evicted;
  }
  ++cam.stats.frames;
  cam.stats.newest_utime = std::max(cam.stats.newest_utime, utime);
  newest_any_ = std::max(newest_any_, utime);

  return AddResult::kAdded;
}

void FrameSynchronizer::SetClockOffset(int camera_index, int64_t offset_us) {
  RIGRECON_CHECK(camera_index >= 0 && camera_index < static_cast<int>(cams_.size()));
  RIGRECON_CHECK(offset_us >= -SyncOptions::kMaxClockOffsetUs && offset_us <= SyncOptions::kMaxClockOffsetUs);
  Camera& cam = cams_[static_cast<std::size_t>(camera_index)];
  const int64_t shift = cam.offset_us - offset_us;  // rig time of every frame of this camera moves by this
  cam.offset_us = offset_us;
  UpdateOffsetWait();
  if (shift == 0) return;
  for (Frame& f : cam.frames) f.utime += shift;
  if (cam.stats.newest_utime != 0) cam.stats.newest_utime += shift;
  newest_any_ = 0;
  for (const Camera& c : cams_) {
    if (!c.frames.empty()) newest_any_ = std::max(newest_any_, c.frames.back().utime);
    newest_any_ = std::max(newest_any_, c.stats.newest_utime);
  }
}

bool FrameSynchronizer::Ready(int64_t t, bool flushing) const {
  if (!started_ || newest_any_ < t) return false;
  if (flushing) return true;
  if (newest_any_ > t + wait_us()) return true;
  for (const Camera& c : cams_) {
    if (c.frames.empty() || c.frames.back().utime < t) return false;
  }
  return true;
}

SyncedFrame FrameSynchronizer::Sample(int64_t t) {
  SyncedFrame out;
  out.utime = t;
  out.points.resize(cams_.size());
  const int64_t tol = options_.tolerance_us;
  for (std::size_t k = 0; k < cams_.size(); ++k) {
    Camera& cam = cams_[k];
    // b: first frame at or after t; a: the one before it.
    auto b = std::lower_bound(cam.frames.begin(), cam.frames.end(), t,
                              [](const Frame& f, int64_t u) { return f.utime < u; });
    PointMap& pts = out.points[k];
    if (b != cam.frames.end() && b->utime == t) {
      pts = b->points;
      out.newest_exposure_utime = std::max(out.newest_exposure_utime, b->utime);
    } else if (b != cam.frames.end() && b != cam.frames.begin()) {
      auto a = std::prev(b);
      if (t - a->utime <= tol && b->utime - t <= tol && a->session == b->session) {
        const double w = static_cast<double>(t - a->utime) / static_cast<double>(b->utime - a->utime);
        auto ia = a->points.begin();
        auto ib = b->points.begin();
        while (ia != a->points.end() && ib != b->points.end()) {  // merge of two sorted maps: common ids
          if (ia->first < ib->first) {
            ++ia;
          } else if (ib->first < ia->first) {
            ++ib;
          } else {
            pts.emplace_hint(pts.end(), ia->first, ia->second + w * (ib->second - ia->second));
            ++ia;
            ++ib;
          }
        }
        out.newest_exposure_utime = std::max(out.newest_exposure_utime, b->utime);
      }
    }
    if (pts.empty()) {
      ++cam.stats.missing;
    } else {
      ++cam.stats.interpolated;
      ++out.num_cameras_present;
    }
  }
  return out;
}

void FrameSynchronizer::Prune() {
  const int64_t keep_from = next_t_ - options_.tolerance_us;
  for (Camera& cam : cams_) {
    while (!cam.frames.empty() && cam.frames.front().utime < keep_from) cam.frames.pop_front();
  }
}

std::vector<SyncedFrame> FrameSynchronizer::Run(bool flushing) {
  std::vector<SyncedFrame> out;
  while (Ready(next_t_, flushing)) {
    const int64_t t = next_t_;
    SyncedFrame f = Sample(t);
    next_t_ = t + options_.period_us;
    if (f.num_cameras_present > 0) {
      ++emitted_;
      out.push_back(std::move(f));
    } else {
      ++skipped_empty_;
      // Jump over a gap in which no camera has frames: the next useful grid time is within the tolerance
      // of the earliest frame after t.
      int64_t earliest = std::numeric_limits<int64_t>::max();
      for (const Camera& cam : cams_) {
        auto it = std::upper_bound(cam.frames.begin(), cam.frames.end(), t,
                                   [](int64_t u, const Frame& fr) { return u < fr.utime; });
        if (it != cam.frames.end()) earliest = std::min(earliest, it->utime);
      }
      if (earliest != std::numeric_limits<int64_t>::max()) {
        next_t_ = std::max(next_t_, GridCeil(earliest - options_.tolerance_us));
      } else {
        // No buffered frame after t although a newer one was seen (it was evicted): nothing can be emitted
        // before the newest time, so jump there instead of stepping one period at a time across the gap.
        next_t_ = std::max(next_t_, GridCeil(newest_any_ - options_.tolerance_us));
      }
    }
    Prune();
  }
  return out;
}

std::vector<SyncedFrame> FrameSynchronizer::Poll() { return Run(false); }
std::vector<SyncedFrame> FrameSynchronizer::Flush() { return Run(true); }

}  // namespace rigrecon::sync
