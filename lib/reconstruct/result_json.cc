#include "reconstruct/result_json.h"

#include <cmath>
#include <sstream>

#include "common/check.h"
#include "planar/planar_result_io.h"

namespace rigrecon::reconstruct {

planar::PlanarResult RigEstimateResult(const RigEstimateInputs& in) {
  RIGRECON_CHECK(in.rig != nullptr && in.trajectory != nullptr);
  if (in.rig->empty()) {
    if (in.last_window) return planar::FailedPlanarResult(in.last_window->status, in.last_window->message);
    return planar::FailedPlanarResult(planar::PlanarMotionStatus::kNoWindow,
                                      "no window was solved (" + std::to_string(in.synced_frames) +
                                          " synchronised frames, window " + std::to_string(in.window_size) + ")");
  }
  planar::PlanarResult e;
  e.status = planar::PlanarMotionStatus::kOk;
  e.message = std::to_string(in.rig->windows_merged) + " windows merged of " + std::to_string(in.windows) +
              " solved; trajectory from the accumulated cameras";
  if (in.last_ok_window) {
    e.model = in.last_ok_window->model;
    e.units = in.last_ok_window->units;
    e.ambiguities = in.last_ok_window->ambiguities;
    e.rms_closed_form_px = in.last_ok_window->rms_closed_form_px;
    e.singular_values = in.last_ok_window->singular_values;
    e.trig_conditioning = in.last_ok_window->trig_conditioning;
    e.dropped_points = in.last_ok_window->dropped_points;
  }
  planar::PlanarMotionSolution& s = e.solution;  // axis frame (continuity.h)
  const auto F = static_cast<Eigen::Index>(in.trajectory->size());
  s.angle.resize(F);
  s.t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const FramePose& p = (*in.trajectory)[static_cast<std::size_t>(f)];
    s.utimes.push_back(p.utime);
    s.angle[f] = p.angle;
    s.t.col(f) = p.t;
  }
  for (const auto& [id, c] : in.rig->cameras) {
    s.cameras.push_back(c);
    if (!c.perspective) e.model = planar::PlanarCameraModel::kAffine;  // a camera without a pose: affine file
  }
  e.rms_px = in.trajectory_rms_px;
  e.solve_time_ms = in.total_solve_ms;
  if (!std::isfinite(e.rms_px) || e.rms_px > in.max_rms_px) {
    // Never an absurd answer reported as OK: the windows were merged one by one, but the whole trajectory
    // through the accumulated cameras does not reproduce the observations.
    e.status = planar::PlanarMotionStatus::kNumericalFailure;
    std::ostringstream os;
    os << "the accumulated estimate does not explain the observations: trajectory reprojection RMS " << e.rms_px
       << " px > reconstruct.merge_max_rms_px " << in.max_rms_px
       << " px (camera clocks neither configured nor estimated? see reconstruct_status_t clock_state); " << e.message;
    e.message = os.str();
  }
  return e;
}

std::string PlanarResultJson(const planar::PlanarResult& e, bool zero_times) {
  if (!zero_times) return planar::PlanarResultToJson(e) + "\n";
  planar::PlanarResult copy = e;
  copy.solve_time_ms = 0.0;
  return planar::PlanarResultToJson(copy) + "\n";
}

}  // namespace rigrecon::reconstruct
