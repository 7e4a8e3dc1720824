#include "reconstruct/result_json.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "common/check.h"

namespace rigrecon::reconstruct {

PlanarEstimate RigEstimateResult(const RigEstimateInputs& in) {
  RIGRECON_CHECK(in.rig != nullptr && in.trajectory != nullptr);
  PlanarEstimate e;
  if (in.rig->empty()) {
    if (in.last_window) {
      e.status = in.last_window->status;
      e.status_name = in.last_window->status_name;
      e.message = in.last_window->message;
    } else {
      e.status = -1;
      e.status_name = "NO_WINDOW";
      e.message = "no window was solved (" + std::to_string(in.synced_frames) + " synchronised frames, window " +
                  std::to_string(in.window_size) + ")";
    }
    return e;
  }
  e.status = 0;
  e.status_name = "OK";
  e.message = std::to_string(in.rig->windows_merged) + " windows merged of " + std::to_string(in.windows) +
              " solved; trajectory from the accumulated cameras";
  if (in.last_ok_window) {
    e.ambiguities = in.last_ok_window->ambiguities;
    e.rms_closed_form_px = in.last_ok_window->rms_closed_form_px;
    e.singular_values = in.last_ok_window->singular_values;
    e.trig_conditioning = in.last_ok_window->trig_conditioning;
    e.dropped_points = in.last_ok_window->dropped_points;
  }
  for (const FramePose& p : *in.trajectory) {
    e.utimes.push_back(p.utime);
    e.angles.push_back(p.angle);
    e.t.push_back(p.t);
  }
  for (const auto& [id, c] : in.rig->cameras) e.cameras.push_back(c);
  e.rms_px = in.trajectory_rms_px;
  e.solve_time_ms = in.total_solve_ms;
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
  return j.dump(1) + "\n";
}

}  // namespace rigrecon::reconstruct
