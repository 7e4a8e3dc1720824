// The service's final result (docs/formats.md rigrecon.planar_result/1): the accumulated rig estimate with the
// whole trajectory as one PlanarEstimate, and its JSON text. With messages.h the one place where the service
// turns the solvers' result types into output.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "reconstruct/continuity.h"
#include "reconstruct/solvers.h"

namespace rigrecon::reconstruct {

struct RigEstimateInputs {
  const RigModel* rig = nullptr;                          // the accumulated estimate (may be empty)
  const std::vector<FramePose>* trajectory = nullptr;     // every pose so far
  double trajectory_rms_px = 0;
  std::optional<PlanarEstimate> last_window, last_ok_window;
  int64_t synced_frames = 0, windows = 0;
  int window_size = 0;
  double total_solve_ms = 0;                              // wall clock, every window
};
// Status OK with the rig's cameras and the trajectory when the rig estimate exists; otherwise the last
// window's status, or NO_WINDOW.
PlanarEstimate RigEstimateResult(const RigEstimateInputs& in);

// rigrecon.planar_result/1 JSON text (docs/formats.md); with `zero_times` the wall-clock solve time is 0.
std::string PlanarResultJson(const PlanarEstimate& e, bool zero_times);

}  // namespace rigrecon::reconstruct
