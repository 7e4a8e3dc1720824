#include "refplane/refplane_result_io.h"

#include <sstream>

#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::refplane {

using io::Json;

namespace {
constexpr const char* kFormat = "rigrecon.refplane_result/1";

Status StatusFromName(const std::string& name, const std::string& what) {
  for (int s = 0; s <= static_cast<int>(Status::kNotConverged); ++s) {
    if (name == StatusName(static_cast<Status>(s))) return static_cast<Status>(s);
  }
  throw InputError(what + ": unknown status \"" + name + "\"");
}

RefineOutcome RefineOutcomeFromName(const std::string& name, const std::string& what) {
  for (int s = 0; s <= static_cast<int>(RefineOutcome::kFailed); ++s) {
    if (name == RefineOutcomeName(static_cast<RefineOutcome>(s))) return static_cast<RefineOutcome>(s);
  }
  throw InputError(what + ": unknown refine_outcome \"" + name + "\"");
}
}  // namespace

std::string RefPlaneResultToJson(const RefPlaneResult& r) {
  Json j;
  j["format"] = kFormat;
  j["status"] = r.status_name();
  j["message"] = r.message;
  j["frame_kind"] = FrameKindName(r.frame_kind);
  j["reference"] = {r.reference[0], r.reference[1], r.reference[2], r.reference[3]};
  j["points"] = Json::object();
  for (const auto& [id, x] : r.points) j["points"][id] = io::VectorToJson(x);
  j["plane_points"] = Json::object();
  for (const auto& [id, x] : r.plane_points) j["plane_points"][id] = io::VectorToJson(x);
  j["views"] = Json::array();
  for (const ViewResult& v : r.views) {
    Json vj;
    vj["camera"] = v.camera;
    vj["utime"] = v.utime;
    vj["center"] = io::VectorToJson(v.center);
    vj["P"] = io::MatrixToJson(v.P);
    vj["input_index"] = v.input_index;
    vj["num_points"] = v.num_points;
    vj["rms_px"] = v.rms_px;
    j["views"].push_back(vj);
  }
  j["singular_value_ratio"] = r.singular_value_ratio;
  j["rms_px"] = r.rms_px;
  j["rms_px_before_refine"] = r.refined ? r.rms_px_before_refine : r.rms_px;
  j["refined"] = r.refined;
  j["excluded_points"] = r.excluded_points;
  j["dropped_points"] = r.dropped_points;
  j["dropped_views"] = r.dropped_views;
  j["solve_time_ms"] = r.timings.total_ms;
  j["null_space_dimension"] = r.null_space_dimension;
  j["smallest_singular_values"] = r.smallest_singular_values;
  j["largest_singular_value"] = r.largest_singular_value;
  j["visibility_rank"] = r.visibility_rank;
  j["visibility_dofs"] = r.visibility_dofs;
  j["path"] = SolverPathName(r.path_used);
  j["reweight_iterations"] = r.reweight_iterations;
  j["inputs"] = {{"views", r.num_views}, {"points", r.num_points}, {"observations", r.num_observations},
                 {"views_given", r.num_views_given}, {"points_given", r.num_points_given}};
  j["linear_status"] = StatusName(r.linear_status);
  j["linear_message"] = r.linear_message;
  j["refine_outcome"] = RefineOutcomeName(r.refine_outcome);
  j["status_change"] = r.status_change;
  j["sigma_px"] = r.sigma_px;
  j["sigma_configured"] = r.sigma_configured;
  j["predicted_error"] = r.predicted_error;
  j["predicted_error_linear"] = r.predicted_error_linear;
  j["max_predicted_error"] = r.max_predicted_error;
  j["jacobian_singular_values"] = r.jacobian_singular_values;
  j["timings_ms"] = {{"total", r.timings.total_ms},
                     {"homographies", r.timings.homographies_ms},
                     {"visibility_check", r.timings.visibility_check_ms},
                     {"near_plane", r.timings.near_plane_ms},
                     {"null_space", r.timings.null_space_ms},
                     {"conditioning", r.timings.conditioning_ms}};
  return io::DumpJson(j, 1, io::JsonNumbers::kSeventeenDigits) + "\n";
}

void WriteRefPlaneResult(const RefPlaneResult& result, const std::string& path) {
  io::WriteTextFile(path, RefPlaneResultToJson(result));
}

RefPlaneResult ParseRefPlaneResult(const std::string& text, const std::string& what) {
  const Json j = io::ParseJson(text, what);
  io::RequireFormat(j, kFormat, what);
  RefPlaneResult r;
  try {
    r.status = StatusFromName(j.at("status").get<std::string>(), what);
    r.message = j.value("message", "");
    const std::string kind = j.at("frame_kind").get<std::string>();
    if (kind != "projective" && kind != "metric") throw InputError(what + ": frame_kind must be projective or metric");
    r.frame_kind = kind == "metric" ? FrameKind::kMetric : FrameKind::kProjective;
    const Json& ref = j.at("reference");
    if (!ref.is_array() || ref.size() != 4) throw InputError(what + ": reference must list 4 ids");
    for (int k = 0; k < 4; ++k) r.reference[k] = ref[k].get<std::string>();
    for (const auto& [id, x] : j.at("points").items()) r.points[id] = io::JsonToVector(x, 3, what + " point " + id);
    if (j.contains("plane_points"))
      for (const auto& [id, x] : j["plane_points"].items())
        r.plane_points[id] = io::JsonToVector(x, 3, what + " plane point " + id);
    int k = 0;
    for (const Json& vj : j.at("views")) {
      ViewResult v;
      v.camera = vj.at("camera").get<std::string>();
      v.utime = vj.at("utime").get<int64_t>();
      v.center = io::JsonToVector(vj.at("center"), 3, what + " view center");
      v.P = io::JsonToMatrix(vj.at("P"), 3, 4, what + " view P");
      v.input_index = vj.value("input_index", k);
      v.num_points = vj.value("num_points", 0);
      v.rms_px = vj.value("rms_px", 0.0);
      r.views.push_back(v);
      ++k;
    }
    r.singular_value_ratio = j.value("singular_value_ratio", 0.0);
    r.rms_px = j.value("rms_px", 0.0);
    r.rms_px_before_refine = j.value("rms_px_before_refine", r.rms_px);
    r.refined = j.value("refined", false);
    if (j.contains("excluded_points")) r.excluded_points = j["excluded_points"].get<std::vector<std::string>>();
    if (j.contains("dropped_points")) r.dropped_points = j["dropped_points"].get<std::vector<std::string>>();
    if (j.contains("dropped_views")) r.dropped_views = j["dropped_views"].get<std::vector<int>>();
    r.timings.total_ms = j.value("solve_time_ms", 0.0);
    r.null_space_dimension = j.value("null_space_dimension", 0);
    if (j.contains("smallest_singular_values"))
      r.smallest_singular_values = j["smallest_singular_values"].get<std::vector<double>>();
    r.largest_singular_value = j.value("largest_singular_value", 0.0);
    r.visibility_rank = j.value("visibility_rank", -1);
    r.visibility_dofs = j.value("visibility_dofs", 0);
    // Extensions (absent in files written before them): defaults = "the linear result, not refined".
    r.linear_status = j.contains("linear_status") ? StatusFromName(j["linear_status"].get<std::string>(), what) : r.status;
    r.linear_message = j.value("linear_message", r.message);
    r.refine_outcome = j.contains("refine_outcome")
                           ? RefineOutcomeFromName(j["refine_outcome"].get<std::string>(), what)
                           : RefineOutcome::kNotRequested;
    r.status_change = j.value("status_change", "");
    r.sigma_px = j.value("sigma_px", 0.0);
    r.sigma_configured = j.value("sigma_configured", false);
    r.predicted_error = j.value("predicted_error", 0.0);
    r.predicted_error_linear = j.value("predicted_error_linear", r.predicted_error);
    r.max_predicted_error = j.value("max_predicted_error", 0.0);
    if (j.contains("jacobian_singular_values"))
      r.jacobian_singular_values = j["jacobian_singular_values"].get<std::vector<double>>();
    if (j.contains("inputs")) {
      r.num_views = j["inputs"].value("views", 0);
      r.num_points = j["inputs"].value("points", 0);
      r.num_observations = j["inputs"].value("observations", 0);
      r.num_views_given = j["inputs"].value("views_given", r.num_views);
      r.num_points_given = j["inputs"].value("points_given", r.num_points);
    }
  } catch (const Json::exception& e) {
    throw InputError(what + ": " + e.what());
  }
  return r;
}

RefPlaneResult ReadRefPlaneResult(const std::string& path) {
  return ParseRefPlaneResult(io::ReadTextFile(path), path);
}

Eigen::Matrix3d IntrinsicsMatrix(const Eigen::Vector4d& k) {
  Eigen::Matrix3d m;
  m << k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1;
  return m;
}

std::vector<View> ViewsFromObservations(const io::Observations& obs, bool with_intrinsics) {
  std::vector<View> views;
  for (const io::ObservationFrame& f : obs.frames) {
    View v;
    v.camera = f.camera;
    v.utime = f.utime;
    v.points = f.points;
    if (with_intrinsics) {
      const io::CameraInfo* c = obs.FindCamera(f.camera);
      if (c == nullptr || !c->K) throw InputError("camera '" + f.camera + "' has no K (needed by --metric)");
      v.K = IntrinsicsMatrix(*c->K);
    }
    views.push_back(std::move(v));
  }
  return views;
}

std::array<std::string, 4> ParseReferenceIds(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b == std::string::npos) throw InputError("--reference: empty id in '" + text + "'");
    parts.push_back(item.substr(b, e - b + 1));
  }
  if (parts.size() == 1 && parts[0].find(':') == std::string::npos) {
    const std::string tag = parts[0];
    return {tag + ":0", tag + ":1", tag + ":2", tag + ":3"};
  }
  if (parts.size() != 4) {
    throw InputError("--reference: expected 4 point ids (ID,ID,ID,ID) or one tag id, got '" + text + "'");
  }
  return {parts[0], parts[1], parts[2], parts[3]};
}

}  // namespace rigrecon::refplane
