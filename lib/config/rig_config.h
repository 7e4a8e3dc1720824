// The rig configuration (YAML, docs/formats.md "Rig configuration"): cameras and their frame sources, tag
// roles, detector parameters, LCM URL and channel names, and the reconstruction window. One file configures
// every process of a rig. Loading validates everything and throws rigrecon::InputError naming the file and
// the key; relative paths are resolved against the YAML file's folder.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "config/detector_config.h"
#include "camera/camera_model.h"

namespace rigrecon::config {

struct LcmConfig {
  std::string url = "udpm://239.255.76.67:7667?ttl=1";
  std::string channel_prefix;
  std::string channel_suffix;
};

struct CameraConfig {
  std::string id;
  std::string backend = "images";   // images | video | v4l2
  std::string source;               // folder/glob, video file, or device path (absolute after loading)
  std::string timestamps;           // images: optional file, one utime (µs) per line (absolute path or "")
  double fps = 30.0;                // file backends without timestamps; v4l2: requested rate
  std::string rate = "realtime";    // realtime | max
  bool loop = false;
  int width = 640;                  // v4l2
  int height = 480;                 // v4l2
  std::string pixel_format = "YUYV";// v4l2: GREY | YUYV | MJPG
  std::string intrinsics;           // optional calibration file (absolute path or ""): OpenCV, ROS camera_info or
                                    // Kalibr camchain YAML (lib/camera/calibration_io.h); "<file>#camN" picks
                                    // one camera of a camchain
  std::optional<camera::CameraModel> model;  // read from `intrinsics` when the config is loaded (rigrecon's
                                             // pixel convention); nullopt without intrinsics
  int64_t clock_offset_us = 0;      // this camera's clock minus the rig clock, within +-1 day
  void Check() const;               // throws InputError
  // Throws InputError naming the file unless `intrinsics` is "" or an existing, readable, non-empty regular
  // file (its contents are the camera model's to read).
  void CheckIntrinsicsFile() const;
};

struct TagsConfig {
  std::string family = "tag36h11";
  std::vector<int> object_ids;      // tags on the moving object
  std::vector<int> world_ids;       // static tags
  std::optional<int> reference_id;  // reference-plane tag (its 4 corners)
  double object_tag_size = 0;       // m, optional
  double world_tag_size = 0;        // m, optional
};

// Real-time settings of the solvers the service runs (lib/reconstruct/real_solvers.cc reads them); YAML
// reconstruct.solver.*. The batch tools keep the solvers' own defaults.
struct RealtimeSolverConfig {
  int planar_max_iterations = 10;             // Levenberg-Marquardt iterations of a window's refinement, 1..1000
  double planar_function_tolerance = 1e-6;    // relative cost change that stops it, (0, 0.1]
  double planar_parameter_tolerance = 1e-8;   // (0, 0.1]
  bool refplane_check_visibility = false;     // the generic-rank pre-check (one more SVD of S)
  std::string refplane_near_plane = "threshold";  // none | iterative | threshold | fixed_count (docs/math.md §B.5)
  double refplane_near_plane_threshold = 0.05;// threshold mode: dis below this is excluded, [0, 1]
  int refplane_reweight_max_iterations = 2;   // re-weighted re-solves (docs/math.md §B.6), 0..100
  void Check() const;                         // throws InputError
};

// Live estimation of the cameras' clock offsets from their tracks (lib/reconstruct/clock_estimator.h,
// docs/math.md §D.2); YAML reconstruct.clock.* (docs/formats.md lists each key with its unit and bounds).
struct ClockEstimationConfig {
  bool estimate = true;                    // estimate the offsets live (false: the configured ones stay)
  int64_t period_us = 2'000'000;           // µs of message time between estimates, 100 ms..1 h
  int64_t verified_period_us = 8'000'000;  // ... once an estimate has been applied or confirmed, 100 ms..1 h
  int64_t history_us = 8'000'000;          // µs: raw samples of this span (newest) enter an estimate, 1 s..10 min
  int64_t min_history_us = 3'000'000;      // µs: a camera joins once it has samples over this span, 0..history_us
  int max_points = 12;                     // tracks per camera (spread over the tags), 1..1000
  double apply_max_std_us = 500;           // µs: an estimate applies once every camera's 1-sigma is below, > 0
  double apply_min_change_us = 200;        // µs: ... and it moves some offset by more than this (and 2 std), >= 0
  double restart_min_change_us = 10000;    // µs: a change this large restarts the reconstruction, >= 0
  double max_offset_us = 200'000;          // µs: bound on one estimate's correction, (0, 10 s]
  double jump_threshold_us = 10'000;       // µs: a frame interval off its seq x period by more is a clock jump, > 0
  void Check() const;                      // throws InputError
};

struct ReconstructConfig {
  int window = 60;                  // F: synchronised frames per window
  int step = 10;                    // S: solve every S synchronised frames
  int64_t period_us = 33333;        // reference time grid
  int64_t sync_tolerance_us = 40000;// max distance of the bracketing frames
  int keyframe_history = 600;       // synchronised frames kept for keyframe selection
  bool refine = true;
  int max_buffer_frames = 256;      // per camera ring buffer

  // The service's remaining live parameters (docs/formats.md lists each with its unit and bounds).
  double keyframe_min_coverage = 0.8;       // sliding window: keyframes' share of the newest frame's points
  int64_t sync_max_delay_us = -1;           // µs, wait for a slow camera (< 0: sync_tolerance_us + period_us)
  int64_t backwards_tolerance_us = 200'000; // µs, how late (out of order) a tag frame may arrive
  double merge_max_rms_px = 5.0;            // merge gate (lib/reconstruct/merge_policy.h)
  double merge_max_camera_rel = 0.3;
  int merge_min_windows_for_gate = 3;
  double reanchor_rms_ratio = 0.25;
  double reanchor_min_rig_rms_px = 0.2;
  double merge_camera_jump_factor = 2.5;    // per-camera residual gate (lib/reconstruct/camera_gate.h)
  double merge_camera_jump_floor_px = 2.0;
  int64_t refplane_period_us = 2'000'000;   // µs between reference-plane solves
  int refplane_max_object_frames = 2;       // keyframes whose object points enter a reference-plane solve
  int64_t status_period_us = 1'000'000;     // µs between reconstruct_status_t
  int64_t max_trajectory_frames = 0;        // poses kept (0 = all)
  bool warm_start = true;                   // refine windows from the rig estimate once there is one
  bool live_async_solve = true;             // live: solve on worker threads (ingest never waits)
  double live_refine_budget_ms = 25.0;      // live: wall-clock budget of a window's refinement (0 = none)
  int live_solver_threads = 2;              // live: threads of a perspective window's bundle adjustment, 1..16
  int live_background_nice = 10;            // live: nice increment of the reference-plane and clock threads, 0..19
  RealtimeSolverConfig solver;
  ClockEstimationConfig clock;

  void Check() const;               // throws InputError
  void CheckService() const;        // the bounds of the service parameters above (Check() calls it)
};

struct RigConfig {
  std::string name;
  std::string path;                 // the file it was loaded from ("" if parsed from text)
  LcmConfig lcm;
  TagsConfig tags;
  DetectorConfig detector;
  std::vector<CameraConfig> cameras;
  ReconstructConfig reconstruct;

  const CameraConfig* FindCamera(const std::string& id) const;
  std::set<std::string> CameraIds() const;
  void Check() const;               // throws InputError
};

RigConfig LoadRigConfig(const std::string& path);
// `base_dir` resolves relative paths.
RigConfig ParseRigConfig(const std::string& yaml_text, const std::string& base_dir, const std::string& what = "rig config");
std::string RigConfigToYaml(const RigConfig& config);

}  // namespace rigrecon::config
