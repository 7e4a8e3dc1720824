// FrameSynchronizer (docs/architecture.md §1, stage 2): cameras are not hardware-triggered, so the service resamples every
// camera's point tracks on one common reference-time grid.
//
// Time: every time here comes from message utimes only (deterministic replay). Camera k stamps exposures on its
// own clock, `camera_utime = rig_utime + clock_offset_us[k]` (docs/formats.md), so a frame's rig time is
// `camera_utime - clock_offset_us[k]`.
//
// Grid: reference times t = n * period_us (n integer, rig clock), starting at the first grid time at or after
// the first frame seen. At t, camera k's observation of point p is
//   - the frame's own pixel if a frame lies exactly at t and sees p;
//   - otherwise the linear interpolation x(t) = x_a + (t - t_a) / (t_b - t_a) (x_b - x_a) between the two
//     bracketing frames a (t_a < t) and b (t_b > t), when t - t_a <= tolerance_us, t_b - t <= tolerance_us,
//     a and b come from the same daemon session (no interpolation across a seq restart) and both see p;
//   - missing otherwise.
// Readiness: t is emitted once every camera has a frame at or after t, or once the newest frame of any camera
// is more than max_delay_us past t (a stalled or dead camera then shows as missing, it does not block the
// rig). A source that publishes each frame at its own stamp (file playback paces by the stamps, so does a replayed
// log) delivers camera k's frame of rig time t at t + clock_offset_us[k] (message time): the wait is therefore
// max_delay_us plus the spread of the offsets in use (max - min, at most max_offset_wait_us), so the camera whose
// clock is furthest ahead is not dropped; it only matters when some camera is late or gone (otherwise t is
// emitted as soon as every camera has passed it). Frames arriving for times already emitted are counted as late (they still serve later grid times if
// they can bracket one). Grid times at which no camera has an observation are skipped (counted).
// Buffers: per camera a time-ordered buffer, pruned of frames that can no longer bracket a future grid time
// and bounded by max_buffer_frames (oldest evicted, counted).
// Seq: a frame whose seq is lower than the previous one's although it is newer in time means the daemon
// restarted (new session); a seq jump of more than one means dropped frames (counted).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::sync {

// Point id -> pixel (u, v), image frame (docs/formats.md pixel convention). Sorted by id.
using PointMap = std::map<std::string, Eigen::Vector2d>;

// Point id of a tag corner (k = 0..3, libapriltag order) or of its centre (k = -1 -> "c"): "<tag>:<k>".
std::string PointId(int tag_id, int k);
// Every detection of `frame` as 5 points (4 corners and the centre).
PointMap PointsOfFrame(const tag_frame_t& frame);

struct SyncOptions {
  static constexpr int64_t kMinPeriodUs = 1000;                   // 1 kHz: faster than any camera of a rig
  static constexpr int64_t kMaxPeriodUs = 10'000'000;             // 10 s (also the cap of the tolerance)
  static constexpr int64_t kMaxClockOffsetUs = 86'400'000'000;    // one day
  static constexpr int64_t kMaxUtime = int64_t{1} << 62;          // frames beyond are refused (kTooLate)
  std::vector<std::string> cameras;            // output order; frames of other cameras are refused
  std::map<std::string, int64_t> clock_offset_us;  // µs, camera clock minus rig clock (missing = 0)
  int64_t period_us = 33333;                   // µs, reference grid spacing (> 0)
  int64_t tolerance_us = 40000;                // µs, max distance from t to each bracketing frame (> 0)
  int64_t max_delay_us = -1;                   // µs, wait for a slow camera; < 0 means tolerance_us + period_us
  int max_buffer_frames = 256;                 // per camera (>= 2)
  int64_t max_offset_wait_us = 250'000;        // µs, cap of the wait's growth by the offsets' spread (0..kMaxPeriodUs)
  void Check() const;                          // throws InputError
};

// One reference time with each camera's (interpolated) points.
struct SyncedFrame {
  int64_t utime = 0;                     // µs, rig clock: the grid time
  std::vector<PointMap> points;          // per camera (SyncOptions::cameras order); empty map = camera missing
  int64_t newest_exposure_utime = 0;     // µs, rig clock: newest exposure among the frames used
  int num_cameras_present = 0;
};

struct CameraSyncStats {
  int64_t frames = 0;          // frames added
  int64_t late = 0;            // arrived after their time was emitted
  int64_t too_late = 0;        // so late they could not serve any future grid time (dropped)
  int64_t duplicates = 0;      // same utime as a buffered frame (dropped)
  int64_t evicted = 0;         // dropped because the buffer was full
  int64_t seq_restarts = 0;    // daemon restarts seen (seq went down while time went up)
  int64_t seq_gaps = 0;        // frames missing according to seq
  int64_t out_of_order = 0;    // arrived older than the camera's newest frame
  int64_t interpolated = 0;    // grid times this camera contributed to
  int64_t missing = 0;         // grid times this camera was missing at
  int64_t newest_utime = 0;    // µs, rig clock
};

class FrameSynchronizer {
 public:
  enum class AddResult { kAdded, kUnknownCamera, kDuplicate, kTooLate };

  explicit FrameSynchronizer(SyncOptions options);  // throws InputError on bad options

  // `camera_utime` on the camera's clock.
  AddResult Add(const std::string& camera, int64_t camera_utime, int64_t seq, PointMap points);
  AddResult Add(const tag_frame_t& frame) { return Add(frame.camera_id, frame.utime, frame.seq, PointsOfFrame(frame)); }

  // Every grid time that is ready, oldest first.
  std::vector<SyncedFrame> Poll();
  // End of stream: emits every remaining grid time that has data, as if all cameras were late.
  std::vector<SyncedFrame> Flush();

  // Changes a camera's clock offset from now on (the live clock estimation, docs/math.md §D.2): its buffered
  // frames move to the rig times the new offset gives (camera_utime - offset_us); frames already emitted stay as
  // they were. Bounds as SyncOptions::clock_offset_us (CHECKed). The options() keep the configured offsets.
  void SetClockOffset(int camera_index, int64_t offset_us);
  int64_t clock_offset_us(int camera_index) const { return cams_[static_cast<std::size_t>(camera_index)].offset_us; }

  const SyncOptions& options() const { return options_; }
  const CameraSyncStats& stats(int camera_index) const { return cams_[static_cast<std::size_t>(camera_index)].stats; }
  int CameraIndex(const std::string& camera) const;  // -1 if unknown
  int64_t emitted() const { return emitted_; }
  int64_t skipped_empty() const { return skipped_empty_; }
  std::size_t buffered(int camera_index) const { return cams_[static_cast<std::size_t>(camera_index)].frames.size(); }
  int64_t next_grid_utime() const { return next_t_; }
  // The wait of a grid time for a late camera: max_delay_us plus the offsets' spread (capped; see the top).
  int64_t wait_us() const { return options_.max_delay_us + offset_wait_us_; }

 private:
  struct Frame {
    int64_t utime = 0;  // rig clock
    int64_t seq = 0;
    int64_t session = 0;
    PointMap points;
  };
  struct Camera {
    std::string id;
    int64_t offset_us = 0;
    std::deque<Frame> frames;  // ascending utime
    int64_t last_seq = -1;     // seq of the newest frame in time
    int64_t session = 0;
    CameraSyncStats stats;
  };

  bool Ready(int64_t t, bool flushing) const;
  SyncedFrame Sample(int64_t t);
  void Prune();
  void UpdateOffsetWait();
  int64_t GridCeil(int64_t utime) const;
  std::vector<SyncedFrame> Run(bool flushing);

  SyncOptions options_;
  std::vector<Camera> cams_;
  bool started_ = false;
  int64_t next_t_ = 0;       // next grid time to emit
  int64_t newest_any_ = 0;   // rig clock, newest frame of any camera
  int64_t emitted_ = 0;
  int64_t skipped_empty_ = 0;
  int64_t offset_wait_us_ = 0;  // min(max - min of the cameras' offsets in use, max_offset_wait_us)
};

}  // namespace rigrecon::sync
