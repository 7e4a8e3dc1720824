#include "planar/planar_result_io.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::planar {

namespace {

using OrderedJson = nlohmann::ordered_json;

template <typename Matrix>
OrderedJson Rows(const Matrix& m) {
  OrderedJson rows = OrderedJson::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    OrderedJson row = OrderedJson::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

std::string PlanarResultToJson(const PlanarResult& r) {
  OrderedJson j;
  j["format"] = "rigrecon.planar_result/1";
  const bool perspective = r.model == PlanarCameraModel::kPerspective;
  if (perspective) {  // the affine output stays as it was (no "model": absent = affine)
    j["model"] = CameraModelName(r.model);
    j["units"] = r.units;
  }
  j["status"] = StatusName(r.status);
  j["message"] = r.message;
  j["ambiguities"] = r.AmbiguityStrings();
  const PlanarMotionSolution& s = r.solution;
  j["axis"] = {s.axis.x(), s.axis.y(), s.axis.z()};
  j["plane_basis"] = Rows(s.plane_basis);
  j["frames"] = OrderedJson::array();
  for (std::size_t f = 0; f < s.utimes.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    j["frames"].push_back({{"utime", s.utimes[f]}, {"angle", s.angle[fi]}, {"t", {s.t(0, fi), s.t(1, fi)}}});
  }
  j["cameras"] = OrderedJson::array();
  for (const auto& c : s.cameras) {
    OrderedJson cj;
    cj["id"] = c.id;
    if (perspective && c.perspective) {
      const camera::CameraModel& m = c.perspective->intrinsics;
      if (m.image_size[0] > 0 && m.image_size[1] > 0) cj["image_size"] = {m.image_size[0], m.image_size[1]};
      cj["K"] = {m.K[0], m.K[1], m.K[2], m.K[3]};
      if (m.HasDistortion())
        cj["distortion"] = {{"model", camera::DistortionModelName(m.distortion.model)}, {"coeffs", m.distortion.coeffs}};
      cj["T_camera_rig"] = Rows(c.perspective->T_camera_rig);
    }
    cj["P"] = Rows(c.P);
    cj["rho"] = c.rho;
    cj["points"] = OrderedJson::object();
    for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
      const Eigen::Vector3d p = c.points.col(static_cast<Eigen::Index>(n));
      cj["points"][c.point_ids[n]] = {p.x(), p.y(), p.z()};
    }
    if (const auto it = r.clock_offsets.find(c.id); it != r.clock_offsets.end()) {  // --estimate-time-offsets
      cj["clock_offset_us"] = it->second.offset_us;
      cj["clock_offset_std_us"] = it->second.std_us;
    }
    j["cameras"].push_back(std::move(cj));
  }
  j["rms_px"] = r.rms_px;
  j["rms_closed_form_px"] = r.rms_closed_form_px;
  j["singular_values"] = r.singular_values;
  j["trig_conditioning"] = r.trig_conditioning;
  j["dropped_points"] = r.dropped_points;
  j["solve_time_ms"] = r.solve_time_ms;
  return io::DumpJson(j, 1, io::JsonNumbers::kSeventeenDigits);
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
  const std::string status = j["status"].get<std::string>();
  const std::optional<PlanarMotionStatus> known = StatusFromName(status);
  if (!known) throw InputError(what + ": unknown status \"" + status + "\"");
  r.status = *known;
  r.closed_form.status = r.status;
  if (j.contains("model")) {
    const std::optional<PlanarCameraModel> model =
        j["model"].is_string() ? CameraModelFromName(j["model"].get<std::string>()) : std::nullopt;
    if (!model) throw InputError(what + ": \"model\" must be \"affine\" or \"perspective\"");
    r.model = *model;
  }
  const bool perspective = r.model == PlanarCameraModel::kPerspective;
  if (j.contains("units")) {
    if (!j["units"].is_string()) throw InputError(what + ": \"units\" is not a string");
    r.units = j["units"].get<std::string>();
  }
  r.message = j.value("message", std::string());
  for (const std::string& a : Strings(j, "ambiguities", what)) {
    const std::optional<PlanarAmbiguityEntry> entry = AmbiguityFromString(a);
    if (!entry) throw InputError(what + ": unknown ambiguity \"" + a + "\"");
    r.ambiguities.push_back(*entry);
  }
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
    if (perspective) {
      PlanarPerspectiveCamera pc;
      if (!cj.contains("K")) throw InputError(cw + ": missing \"K\" (perspective model)");
      const Eigen::VectorXd K = io::JsonToVector(cj["K"], 4, cw + " K");
      for (int i = 0; i < 4; ++i) pc.intrinsics.K[static_cast<std::size_t>(i)] = K[i];
      if (cj.contains("image_size")) {
        const Eigen::VectorXd wh = io::JsonToVector(cj["image_size"], 2, cw + " image_size");
        pc.intrinsics.image_size = {static_cast<int>(wh[0]), static_cast<int>(wh[1])};
      }
      if (cj.contains("distortion") && !cj["distortion"].is_null())
        pc.intrinsics.distortion = io::ParseDistortionJson(cj["distortion"], cw);
      if (const std::string why = pc.intrinsics.Validate(); !why.empty()) throw InputError(cw + ": " + why);
      if (!cj.contains("T_camera_rig")) throw InputError(cw + ": missing \"T_camera_rig\" (perspective model)");
      pc.T_camera_rig = io::JsonToMatrix(cj["T_camera_rig"], 4, 4, cw + " T_camera_rig");
      const Eigen::Matrix3d R = pc.T_camera_rig.topLeftCorner<3, 3>();
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0 ||
          (pc.T_camera_rig.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
        throw InputError(cw + ": \"T_camera_rig\" is not a rigid transform (rotation, translation; last row 0 0 0 1)");
      c.perspective = pc;
    }
    if (!cj.contains("P") && !perspective) throw InputError(cw + ": missing \"P\"");
    if (cj.contains("P")) c.P = io::JsonToMatrix(cj["P"], 2, 4, cw + " P");
    c.rho = cj.contains("rho") ? Number(cj, "rho", cw) : 0.0;
    if (!cj.contains("points") || !cj["points"].is_object()) throw InputError(cw + ": missing \"points\" object");
    c.points.resize(3, static_cast<Eigen::Index>(cj["points"].size()));
    Eigen::Index n = 0;
    for (const auto& [id, p] : cj["points"].items()) {
      c.point_ids.push_back(id);
      c.points.col(n++) = io::JsonToVector(p, 3, cw + " point '" + id + "'");
    }
    if (cj.contains("clock_offset_us"))
      r.clock_offsets[c.id] = {Number(cj, "clock_offset_us", cw), Number(cj, "clock_offset_std_us", cw)};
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

namespace {
// The truth's object frames (utime, angle, t) into either solution layout.
template <typename Solution>
void TruthFrames(const io::GroundTruth& gt, Solution* s) {
  const auto F = static_cast<Eigen::Index>(gt.object_frames.size());
  s->angle.resize(F);
  s->t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const auto& fr = gt.object_frames[static_cast<std::size_t>(f)];
    s->utimes.push_back(fr.utime);
    s->angle[f] = fr.angle;
    s->t.col(f) = fr.t;
  }
}
}  // namespace

PlanarMotionSolution TruthToSolution(const io::GroundTruth& gt) {
  PlanarMotionSolution s;
  s.axis = gt.axis;
  s.plane_basis = gt.plane_basis;
  TruthFrames(gt, &s);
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

PerspectivePlanarSolution TruthToPerspectiveSolution(const io::GroundTruth& gt,
                                                     std::vector<camera::CameraModel>* intrinsics) {
  PerspectivePlanarSolution s;
  Eigen::Matrix3d U;  // axis-frame coordinates = U * world
  U << gt.plane_basis.transpose(), gt.axis.transpose();
  Eigen::Matrix4d T_world_axis = Eigen::Matrix4d::Identity();
  T_world_axis.topLeftCorner<3, 3>() = U.transpose();
  TruthFrames(gt, &s);
  if (intrinsics != nullptr) intrinsics->clear();
  for (const auto& c : gt.cameras) {
    if (!c.K || !c.T_camera_world)
      throw InputError("ground truth: camera '" + c.id + "' is not perspective (no K or T_camera_world) to score against");
    PerspectiveCameraSolution cs;
    cs.id = c.id;
    cs.T_camera_rig = *c.T_camera_world * T_world_axis;
    cs.points.resize(3, static_cast<Eigen::Index>(gt.object_points.size()));
    Eigen::Index n = 0;
    for (const auto& [id, p] : gt.object_points) {
      cs.point_ids.push_back(id);
      cs.points.col(n++) = U * p;
    }
    s.cameras.push_back(std::move(cs));
    if (intrinsics != nullptr) {
      camera::CameraModel m;
      m.image_size = {c.width, c.height};
      m.K = {(*c.K)[0], (*c.K)[1], (*c.K)[2], (*c.K)[3]};
      m.distortion = c.distortion;
      intrinsics->push_back(m);
    }
  }
  s.units = gt.units;
  return s;
}

}  // namespace rigrecon::planar
