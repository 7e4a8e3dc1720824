#include "io/observations.h"

#include <set>

#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::io {

std::optional<camera::CameraModel> CameraInfo::Model() const {
  if (!K) return std::nullopt;
  camera::CameraModel m;
  m.image_size = {width, height};
  m.K = {(*K)[0], (*K)[1], (*K)[2], (*K)[3]};
  m.distortion = distortion;
  return m;
}


const CameraInfo* Observations::FindCamera(const std::string& id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

Observations ParseObservations(const std::string& json_text, const std::string& what) {
  const Json j = ParseJson(json_text, what);
  RequireFormat(j, "rigrecon.observations/1", what);
  Observations obs;
  if (!j.contains("cameras") || !j["cameras"].is_array()) throw InputError(what + ": missing \"cameras\" array");
  std::set<std::string> ids;
  for (const auto& c : j["cameras"]) {
    CameraInfo info;
    if (!c.is_object() || !c.contains("id") || !c["id"].is_string()) throw InputError(what + ": camera without a string \"id\"");
    info.id = c["id"].get<std::string>();
    if (!ids.insert(info.id).second) throw InputError(what + ": camera id '" + info.id + "' appears twice");
    const std::string cw = what + ": camera '" + info.id + "'";
    if (c.contains("image_size")) {
      const Eigen::VectorXd s = JsonToVector(c["image_size"], 2, cw + " image_size");
      info.width = static_cast<int>(s[0]);
      info.height = static_cast<int>(s[1]);
      if (info.width <= 0 || info.height <= 0) throw InputError(cw + ": image_size must be positive");
    }
    if (c.contains("K") && !c["K"].is_null()) info.K = JsonToVector(c["K"], 4, cw + " K");
    if (c.contains("distortion") && !c["distortion"].is_null()) {
      if (!info.K) throw InputError(cw + ": distortion without K");
      info.distortion = ParseDistortionJson(c["distortion"], cw);
    }
    if (const auto model = info.Model()) {
      const std::string problem = model->Validate();
      if (!problem.empty()) throw InputError(cw + ": " + problem);
    }
    obs.cameras.push_back(std::move(info));
  }
  if (!j.contains("frames") || !j["frames"].is_array()) throw InputError(what + ": missing \"frames\" array");
  std::size_t index = 0;
  for (const auto& f : j["frames"]) {
    const std::string fw = what + ": frames[" + std::to_string(index++) + "]";
    if (!f.is_object()) throw InputError(fw + " is not an object");
    ObservationFrame frame;
    if (!f.contains("utime") || !f["utime"].is_number_integer()) throw InputError(fw + ": missing integer \"utime\"");
    frame.utime = f["utime"].get<int64_t>();
    if (!f.contains("camera") || !f["camera"].is_string()) throw InputError(fw + ": missing string \"camera\"");
    frame.camera = f["camera"].get<std::string>();
    const CameraInfo* cam = obs.FindCamera(frame.camera);
    if (cam == nullptr) throw InputError(fw + ": unknown camera '" + frame.camera + "'");
    if (!f.contains("points") || !f["points"].is_object()) throw InputError(fw + ": missing \"points\" object");
    for (const auto& [id, uv] : f["points"].items()) {
      frame.points[id] = JsonToVector(uv, 2, fw + " point '" + id + "'");
    }
    obs.frames.push_back(std::move(frame));
  }
  return obs;
}

Observations ReadObservations(const std::string& path) { return ParseObservations(ReadTextFile(path), path); }

std::string ObservationsToJson(const Observations& obs) {
  Json j;
  j["format"] = "rigrecon.observations/1";
  j["cameras"] = Json::array();
  for (const auto& c : obs.cameras) {
    Json cj;
    cj["id"] = c.id;
    cj["image_size"] = {c.width, c.height};
    if (c.K) cj["K"] = VectorToJson(*c.K);
    if (c.distortion.model != camera::DistortionModel::kNone) {
      cj["distortion"] = DistortionToJson(c.distortion);
    }
    j["cameras"].push_back(cj);
  }
  j["frames"] = Json::array();
  for (const auto& f : obs.frames) {
    Json fj;
    fj["utime"] = f.utime;
    fj["camera"] = f.camera;
    fj["points"] = Json::object();
    for (const auto& [id, uv] : f.points) fj["points"][id] = {uv.x(), uv.y()};
    j["frames"].push_back(fj);
  }
  return j.dump(1) + "\n";
}

void WriteObservations(const Observations& obs, const std::string& path) { WriteTextFile(path, ObservationsToJson(obs)); }

}  // namespace rigrecon::io
