// Test support for the reconstruction service: a ground-truth scene (a tagged box moving on a plane, static
// world tags and a reference tag on the ground, scaled-orthographic cameras that are not triggered together),
// the tag_frame_t stream the capture daemons would publish for it (with clock offsets, random drops, noise,
// daemon outages that restart seq at 0), lcm-log writing/reading through lcm::LogFile, and an oracle planar
// solver that returns the exact solution of any window in a random member of the gauge group of docs/math.md §A.9
// (so the service's continuity has to undo a different gauge every window).
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/observations.h"
#include "reconstruct/continuity.h"
#include "reconstruct/solvers.h"
#include "sync/frame_synchronizer.h"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::reconstruct::testing {

struct Outage {
  int camera = 0;
  double from_s = 0, to_s = 0;  // s since the start: no frames; afterwards the daemon restarts with seq 0
};

struct ClockStep {
  int camera = 0;
  double at_s = 0;     // s since the start: from this exposure on, the camera's stamps are `step_us` later
  int64_t step_us = 0; // (its host clock stepped; seq continues)
};

struct SceneOptions {
  int num_cameras = 4;
  double fps = 30;
  double duration_s = 10;
  int64_t start_utime = 1'700'000'000'000'000;  // µs, rig clock: first exposure
  int64_t motion_origin_utime = 0;               // µs, rig clock: t = 0 of the motion (0: start_utime); lets a
                                                 // long run be generated in consecutive chunks
  int64_t first_seq = 0;                         // seq of each camera's first frame (chunks continue it)
  std::vector<int64_t> clock_offset_us;          // per camera: camera clock minus rig clock (default 0)
  double noise_px = 0;                           // Gaussian pixel noise (sigma)
  double drop_probability = 0;                   // per frame, seq still advances (a gap)
  std::vector<Outage> outages;
  std::vector<ClockStep> clock_steps;
  int64_t transport_delay_us = 5000;             // exposure -> arrival (log event time)
  uint32_t seed = 1;
  int width = 640, height = 480;
  bool straight_line = false;                    // constant-speed straight line without rotation instead of the
                                                 // swinging motion (clock offsets unobservable, docs/math.md §D.2)
};

struct LogEvent {
  int64_t timestamp = 0;  // µs: receive time
  std::string channel;
  std::vector<uint8_t> data;
};

class SyntheticRig {
 public:
  explicit SyntheticRig(SceneOptions options);

  // A rig configuration for this scene (window F, step S; the clock offsets are configured only if asked, and
  // estimated live, reconstruct.clock.estimate, only if not).
  config::RigConfig Config(int window = 30, int step = 10, bool configure_offsets = true) const;
  // Every frame of every camera, in arrival order (exposure + transport delay).
  const std::vector<tag_frame_t>& frames() const { return frames_; }
  const std::vector<int64_t>& arrival() const { return arrival_; }
  std::vector<LogEvent> Events(const std::string& prefix = "", const std::string& suffix = "") const;

  // Ground truth at a rig time (docs/math.md §A.0, axis e3, plane basis [e1 e2]).
  double Angle(int64_t rig_utime) const;
  Eigen::Vector2d Translation(int64_t rig_utime) const;
  const Eigen::Matrix<double, 2, 4>& P(int camera) const { return P_[static_cast<std::size_t>(camera)]; }
  std::string CameraId(int camera) const { return "cam" + std::to_string(camera); }
  const std::map<std::string, Eigen::Vector3d>& object_points() const { return object_points_; }
  const std::map<std::string, Eigen::Vector3d>& world_points() const { return world_points_; }
  const SceneOptions& options() const { return options_; }
  io::GroundTruth GroundTruth() const;
  // Exact pixel of object point `id` in `camera` at rig time `utime` (no noise).
  Eigen::Vector2d Project(int camera, const Eigen::Vector3d& object_point, int64_t rig_utime) const;

 private:
  void Generate();
  int64_t Origin() const { return options_.motion_origin_utime != 0 ? options_.motion_origin_utime : options_.start_utime; }

  SceneOptions options_;
  std::vector<Eigen::Matrix<double, 2, 4>> P_;
  std::vector<Eigen::Vector3d> forward_;  // camera viewing directions (world)
  std::map<std::string, Eigen::Vector3d> object_points_, world_points_;
  std::map<int, Eigen::Vector3d> object_tag_normal_, world_tag_normal_;
  std::vector<tag_frame_t> frames_;
  std::vector<int64_t> arrival_;
};

// Ground truth as an accumulated rig estimate: the true cameras, every object point for every camera, one
// window merged (the truth's frame is an axis frame: axis e3, plane basis [e1 e2]).
RigModel TruthRigModel(const SyntheticRig& rig);

// The synchronised frames the service would see at rig times t0 + i dt, i = 0..count-1: every camera's exact
// (noise-free) object points, in SyncedFrame::points order cam0, cam1, ...
std::deque<sync::SyncedFrame> TruthSyncedFrames(const SyntheticRig& rig, int64_t t0, int count, int64_t dt);

// A window's exact observations (every camera, every object point) at rig times t0 + f dt, f = 0..frames-1:
// the input the oracle solver answers exactly.
io::Observations TruthWindowObservations(const SyntheticRig& rig, int64_t t0, int frames, int64_t dt);

void WriteLog(const std::string& path, const std::vector<LogEvent>& events);  // throws on failure
std::vector<LogEvent> ReadLog(const std::string& path);

// Exact solution of each window in a random gauge (seeded by the window's first utime): what a perfect
// planar solver could return. Status TOO_FEW_FRAMES (1) below 14 frames, like the real closed form needs.
class OracleSolver : public PlanarWindowSolver {
 public:
  explicit OracleSolver(const SyntheticRig* rig, bool random_gauge = true) : rig_(rig), random_gauge_(random_gauge) {}
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override;
  int calls() const { return calls_; }
  double max_self_check_px() const { return max_self_check_px_; }

 private:
  const SyntheticRig* rig_;
  bool random_gauge_;
  int calls_ = 0;
  double max_self_check_px_ = 0;
};

}  // namespace rigrecon::reconstruct::testing
