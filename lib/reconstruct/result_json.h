// The service's final result (docs/formats.md rigrecon.planar_result/1): the accumulated rig estimate with the
// whole trajectory as one planar::PlanarResult, and its JSON text (lib/planar's one writer). With messages.h the
// one place where the service turns the solvers' results into output.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "planar/planar_pipeline.h"
#include "reconstruct/continuity.h"

namespace rigrecon::reconstruct {

struct RigEstimateInputs {
  const RigModel* rig = nullptr;                          // the accumulated estimate (may be empty)
  const std::vector<FramePose>* trajectory = nullptr;     // every pose so far
  double trajectory_rms_px = 0;
  std::optional<planar::PlanarResult> last_window, last_ok_window;
  int64_t synced_frames = 0, windows = 0;
  int window_size = 0;
  double total_solve_ms = 0;                              // wall clock, every window
  double max_rms_px = 5.0;  // reconstruct.merge_max_rms_px: the bound a window must meet to be merged
};
// Status OK with the rig's cameras and the trajectory (axis frame) when the rig estimate exists and its
// trajectory reprojection RMS is finite and within max_rms_px; NUMERICAL_FAILURE (content kept, message saying
// why) when the accumulated estimate does not explain the observations (e.g. camera clocks neither configured
// nor estimated); otherwise the last window's status, or NO_WINDOW.
planar::PlanarResult RigEstimateResult(const RigEstimateInputs& in);

// rigrecon.planar_result/1 JSON text (planar_result_io.h) with a final newline; with `zero_times` the
// wall-clock solve time is 0.
std::string PlanarResultJson(const planar::PlanarResult& e, bool zero_times);

}  // namespace rigrecon::reconstruct
