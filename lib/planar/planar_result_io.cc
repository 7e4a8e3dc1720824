#include "planar/planar_result_io.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::planar {

PlanarResult MakePlanarResult(const PlanarMotionSolution& solution, const PlanarMotionSummary& summary,
                              const PlanarRefineSummary* refine, const PlanarMotionOptions& options) {
  PlanarResult r;
  r.status = StatusName(summary.status);
  r.message = summary.message;
  r.rms_closed_form_px = summary.rms_px;
  r.rms_px = summary.rms_px;
  r.singular_values = summary.singular_values;
  r.trig_conditioning = summary.trig_conditioning;
  r.solve_time_ms = summary.total_ms;
  for (const auto& a : summary.ambiguities)
    r.ambiguities.push_back(std::string(AmbiguityName(a.kind)) + (a.camera_id.empty() ? "" : ":" + a.camera_id));
  if (summary.has_solution) r.solution = solution;
  if (refine != nullptr && summary.has_solution) {
    r.solve_time_ms += refine->time_ms;
    if (refine->success) {
      r.rms_px = refine->final_rms_px;
      const double floor_px = std::max(std::sqrt(2.0) * summary.noise_sigma_px, 1e-6);
      if (!summary.IsOk() && summary.status == PlanarMotionStatus::kTrigIllConditioned &&
          refine->final_rms_px <= options.max_rms_to_noise * floor_px) {
        r.status = StatusName(PlanarMotionStatus::kOk);
        r.message = "closed form was a poor start (" + summary.message + "); refinement reached the noise floor";
      }
    }
  }
  return r;
}

std::string PlanarResultToJson(const PlanarResult& r) {
  using io::Json;
  Json j;
  j["format"] = "rigrecon.planar_result/1";
  j["status"] = r.status;
  j["message"] = r.message;
  j["ambiguities"] = r.ambiguities;
  j["axis"] = io::VectorToJson(r.solution.axis);
  j["plane_basis"] = io::MatrixToJson(r.solution.plane_basis);
  j["frames"] = Json::array();
  for (std::size_t f = 0; f < r.solution.utimes.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    j["frames"].push_back({{"utime", r.solution.utimes[f]},
                           {"angle", r.solution.angle[fi]},
                           {"t", {r.solution.t(0, fi), r.solution.t(1, fi)}}});
  }
  j["cameras"] = Json::array();
  for (const auto& c : r.solution.cameras) {
    Json cj;
    cj["id"] = c.id;
    cj["P"] = io::MatrixToJson(c.P);
    cj["rho"] = c.rho;
    cj["points"] = Json::object();
    for (std::size_t n = 0; n < c.point_ids.size(); ++n)
      cj["points"][c.point_ids[n]] = io::VectorToJson(c.points.col(static_cast<Eigen::Index>(n)));
    j["cameras"].push_back(cj);
  }
  j["rms_px"] = r.rms_px;
  j["rms_closed_form_px"] = r.rms_closed_form_px;
  j["singular_values"] = r.singular_values;
  j["trig_conditioning"] = r.trig_conditioning;
  j["dropped_points"] = r.dropped_points;
  j["solve_time_ms"] = r.solve_time_ms;
  return io::DumpJson(j, 1);
}

namespace {
double Number(const io::Json& j, const char* key, const std::string& what) {
  if (!j.contains(key) || !j[key].is_number()) throw InputError(what + ": missing number \"" + key + "\"");
  return j[key].get<double>();
}
std::vector<std::string> Strings(const io::Json& j, const char* key, const std::string& what) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  if (!j[key].is_array()) throw InputError(what + ": \"" + key + "\" is not an array");
  for (const auto& s : j[key]) {
    if (!s.is_string()) throw InputError(what + ": \"" + key + "\" holds a non-string");
    out.push_back(s.get<std::string>());
  }
  return out;
}
}  // namespace

PlanarResult ParsePlanarResult(const std::string& text, const std::string& what) {
  const io::Json j = io::ParseJson(text, what);
  io::RequireFormat(j, "rigrecon.planar_result/1", what);
  PlanarResult r;
  if (!j.contains("status") || !j["status"].is_string()) throw InputError(what + ": missing string \"status\"");
  r.status = j["status"].get<std::string>();
  r.message = j.value("message", std::string());
  r.ambiguities = Strings(j, "ambiguities", what);
  r.dropped_points = Strings(j, "dropped_points", what);
  if (j.contains("axis")) r.solution.axis = io::JsonToVector(j["axis"], 3, what + ": axis");
  if (j.contains("plane_basis")) r.solution.plane_basis = io::JsonToMatrix(j["plane_basis"], 3, 2, what + ": plane_basis");
  if (!j.contains("frames") || !j["frames"].is_array()) throw InputError(what + ": missing \"frames\" array");
  const auto F = static_cast<Eigen::Index>(j["frames"].size());
  r.solution.angle.resize(F);
  r.solution.t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const auto& fj = j["frames"][static_cast<std::size_t>(f)];
    const std::string fw = what + ": frames[" + std::to_string(f) + "]";
    if (!fj.is_object() || !fj.contains("utime") || !fj["utime"].is_number_integer())
      throw InputError(fw + ": missing integer \"utime\"");
    r.solution.utimes.push_back(fj["utime"].get<int64_t>());
    r.solution.angle[f] = Number(fj, "angle", fw);
    if (!fj.contains("t")) throw InputError(fw + ": missing \"t\"");
    r.solution.t.col(f) = io::JsonToVector(fj["t"], 2, fw + " t");
  }
  if (!j.contains("cameras") || !j["cameras"].is_array()) throw InputError(what + ": missing \"cameras\" array");
  for (const auto& cj : j["cameras"]) {
    PlanarCameraSolution c;
    if (!cj.is_object() || !cj.contains("id") || !cj["id"].is_string()) throw InputError(what + ": camera without \"id\"");
    c.id = cj["id"].get<std::string>();
    const std::string cw = what + ": camera '" + c.id + "'";
    if (!cj.contains("P")) throw InputError(cw + ": missing \"P\"");
    c.P = io::JsonToMatrix(cj["P"], 2, 4, cw + " P");
    c.rho = cj.contains("rho") ? Number(cj, "rho", cw) : 0.0;
    if (!cj.contains("points") || !cj["points"].is_object()) throw InputError(cw + ": missing \"points\" object");
    c.points.resize(3, static_cast<Eigen::Index>(cj["points"].size()));
    Eigen::Index n = 0;
    for (const auto& [id, p] : cj["points"].items()) {
      c.point_ids.push_back(id);
      c.points.col(n++) = io::JsonToVector(p, 3, cw + " point '" + id + "'");
    }
    r.solution.cameras.push_back(std::move(c));
  }
  r.rms_px = j.contains("rms_px") ? Number(j, "rms_px", what) : 0.0;
  r.rms_closed_form_px = j.contains("rms_closed_form_px") ? Number(j, "rms_closed_form_px", what) : 0.0;
  if (j.contains("singular_values")) {
    if (!j["singular_values"].is_array()) throw InputError(what + ": singular_values is not an array");
    for (const auto& v : j["singular_values"]) {
      if (!v.is_number()) throw InputError(what + ": singular_values holds a non-number");
      r.singular_values.push_back(v.get<double>());
    }
  }
  r.trig_conditioning = j.contains("trig_conditioning") ? Number(j, "trig_conditioning", what) : 0.0;
  r.solve_time_ms = j.contains("solve_time_ms") ? Number(j, "solve_time_ms", what) : 0.0;
  return r;
}

PlanarResult ReadPlanarResult(const std::string& path) { return ParsePlanarResult(io::ReadTextFile(path), path); }

void WritePlanarResult(const PlanarResult& result, const std::string& path) {
  io::WriteTextFile(path, PlanarResultToJson(result) + "\n");
}

PlanarMotionProblem BuildPlanarProblem(const io::Observations& obs, std::vector<std::string>* dropped,
                                       std::vector<std::string>* dropped_detail) {
  // camera -> utime -> frame index
  std::map<std::string, std::map<int64_t, const io::ObservationFrame*>> by_camera;
  for (const auto& f : obs.frames) {
    auto& m = by_camera[f.camera];
    if (!m.emplace(f.utime, &f).second)
      throw InputError("observations: camera '" + f.camera + "' has two frames with utime " + std::to_string(f.utime));
  }
  std::vector<std::string> camera_ids;
  for (const auto& c : obs.cameras)
    if (by_camera.count(c.id)) camera_ids.push_back(c.id);
  if (camera_ids.empty()) throw InputError("observations: no frames");
  std::vector<int64_t> utimes;
  for (const auto& [u, f] : by_camera[camera_ids[0]]) {
    bool all = true;
    for (const auto& id : camera_ids) all = all && by_camera[id].count(u) > 0;
    if (all) utimes.push_back(u);
  }
  if (utimes.empty()) throw InputError("observations: no utime is shared by all cameras (frames are matched by identical utime)");
  PlanarMotionProblem p;
  p.utimes = utimes;
  std::set<std::string> dropped_ids;
  for (const auto& id : camera_ids) {
    const auto& frames = by_camera[id];
    std::map<std::string, int> count;
    for (int64_t u : utimes)
      for (const auto& [pid, uv] : frames.at(u)->points) ++count[pid];
    PlanarCameraObservations c;
    c.id = id;
    for (const auto& [pid, n] : count) {
      if (n == static_cast<int>(utimes.size())) {
        c.point_ids.push_back(pid);
      } else {
        dropped_ids.insert(pid);
        if (dropped_detail != nullptr) dropped_detail->push_back(id + "/" + pid);
      }
    }
    if (c.point_ids.empty()) continue;
    c.W.resize(static_cast<Eigen::Index>(utimes.size()), static_cast<Eigen::Index>(2 * c.point_ids.size()));
    for (std::size_t f = 0; f < utimes.size(); ++f) {
      const auto& pts = frames.at(utimes[f])->points;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
        const Eigen::Vector2d& uv = pts.at(c.point_ids[n]);
        c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n)) = uv.x();
        c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n + 1)) = uv.y();
      }
    }
    p.cameras.push_back(std::move(c));
  }
  if (p.cameras.empty()) throw InputError("observations: no point is seen in every frame of its camera");
  if (dropped != nullptr) dropped->assign(dropped_ids.begin(), dropped_ids.end());
  return p;
}

PlanarMotionSolution TruthToSolution(const io::GroundTruth& gt) {
  PlanarMotionSolution s;
  s.axis = gt.axis;
  s.plane_basis = gt.plane_basis;
  const auto F = static_cast<Eigen::Index>(gt.object_frames.size());
  s.angle.resize(F);
  s.t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const auto& fr = gt.object_frames[static_cast<std::size_t>(f)];
    s.utimes.push_back(fr.utime);
    s.angle[f] = fr.angle;
    s.t.col(f) = fr.t;
  }
  for (const auto& c : gt.cameras) {
    if (!c.P_affine) throw InputError("ground truth: camera '" + c.id + "' has no P_affine to score against");
    PlanarCameraSolution cs;
    cs.id = c.id;
    cs.P = *c.P_affine;
    cs.points.resize(3, static_cast<Eigen::Index>(gt.object_points.size()));
    Eigen::Index n = 0;
    for (const auto& [id, p] : gt.object_points) {
      cs.point_ids.push_back(id);
      cs.points.col(n++) = p;
    }
    s.cameras.push_back(std::move(cs));
  }
  return s;
}

}  // namespace rigrecon::planar
