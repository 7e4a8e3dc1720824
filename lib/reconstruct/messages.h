// Message building of the reconstruction service (docs/architecture.md §1 stage 7, §3): the LCM messages it
// publishes, as free functions of plain values. Together with result_json.h this is the one place where the
// solvers' result types (solvers.h) are turned into the service's output.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "planar/planar_pipeline.h"
#include "reconstruct/solvers.h"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"

namespace rigrecon::reconstruct {

// Unwrapped range of the angles (rad): max - min after unwrapping consecutive differences into (-pi, pi]
// (the window's keyframe spread, docs/math.md §C.1). 0 for fewer than 2 angles.
double AngleSpread(const Eigen::VectorXd& angles);

struct PlanarMessageInfo {
  int64_t utime = 0;         // µs, rig clock: newest synchronised frame of the window
  int64_t seq = 0;
  double latency_ms = 0;     // now - newest exposure of the window
  double solve_ms = 0;       // wall clock (0 in deterministic replays)
};
// planar_motion_t of one window. `cameras`: the cameras to publish (the rig estimate's when the window was
// merged, else the window's own). Frames are published only when utimes, angle and t agree in length.
planar_motion_t PlanarMotionMessage(const planar::PlanarResult& window,
                                    const std::vector<planar::PlanarCameraSolution>& cameras,
                                    const PlanarMessageInfo& info);

// refplane_t of one reference-plane solve; `zero_times` publishes the solve time as 0 (deterministic replay).
refplane_t RefplaneMessage(const refplane::RefPlaneResult& result, int64_t utime, int64_t seq, bool zero_times);

// Everything reconstruct_status_t reports, gathered by the Reconstructor.
struct StatusReport {
  int64_t utime = 0;
  int64_t seq = 0;
  std::string state;                                      // waiting | running | degraded | stopping
  std::vector<std::string> camera_ids;
  std::vector<int64_t> frames_accepted, last_frame_utime;  // per camera
  std::vector<std::pair<std::string, int64_t>> rejects;   // the router's counters, by reason
  int64_t sync_too_late = 0, sync_duplicates = 0;         // the synchroniser's, summed over the cameras
  int window_fill = 0, window_size = 0;
  int64_t windows = 0, windows_ok = 0;
  std::string last_planar_status, last_refplane_status;
  double solve_ms_p50 = 0, solve_ms_p99 = 0;              // 0 when deterministic
  double latency_ms_p50 = 0, latency_ms_p99 = 0;
  // Clock offsets (clock_estimator.h): per camera (camera_ids order; missing entries are published as
  // configured: offset 0, std -1, state "configured").
  std::string clock_state = "disabled", clock_status, clock_message;
  std::vector<double> clock_offset_us, clock_offset_std_us, clock_estimate_us, clock_estimate_std_us;
  std::vector<std::string> clock_camera_state;
  int64_t clock_estimates = 0, clock_applied = 0, clock_jumps = 0;
  double clock_estimate_ms_p50 = 0, clock_estimate_ms_p99 = 0;
};
reconstruct_status_t StatusMessage(const StatusReport& report);

}  // namespace rigrecon::reconstruct
