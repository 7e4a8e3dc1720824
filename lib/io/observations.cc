#include "io/observations.h"

#include <set>
#include <tuple>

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

namespace {

Observations ParseObservationsUnguarded(const std::string& json_text, const std::string& what) {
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
      std::tie(info.width, info.height) = JsonToImageSize(c["image_size"], cw + " image_size");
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
    frame.utime = JsonToUtime(f["utime"], fw);
    if (!f.contains("camera") || !f["camera"].is_string()) throw InputError(fw + ": missing string \"camera\"");
    frame.camera = f["camera"].get<std::string>();
    const CameraInfo* cam = obs.FindCamera(frame.camera);
    if (cam == nullptr) throw InputError(fw + ": unknown camera '" + frame.camera + "'");
    if (!f.contains("points") || !f["points"].is_object()) throw InputError(fw + ": missing \"points\" object");
    for (const auto& [id, uv] : f["points"].items()) {
      const std::string pw = fw + " point '" + id + "'";
      frame.points[id] = JsonToVector(uv, 2, pw);
      CheckPixel(frame.points[id], cam->width, cam->height, pw);
    }
    obs.frames.push_back(std::move(frame));
  }
  if (j.contains("tags") && !j["tags"].is_null()) {
    const Json& t = j["tags"];
    if (!t.is_object()) throw InputError(what + ": \"tags\" must be an object");
    TagRoles roles;
    for (const auto& [key, ids] : {std::pair{"object_ids", &roles.object_ids}, std::pair{"world_ids", &roles.world_ids}}) {
      if (!t.contains(key)) continue;
      if (!t[key].is_array()) throw InputError(what + ": tags." + key + " must be an array of tag ids");
      for (const auto& id : t[key]) {
        if (!id.is_number_integer() || id.get<int64_t>() < 0) throw InputError(what + ": tags." + key + " holds a bad tag id");
        ids->push_back(id.get<int>());
      }
    }
    if (t.contains("reference_id") && !t["reference_id"].is_null()) {
      if (!t["reference_id"].is_number_integer()) throw InputError(what + ": tags.reference_id must be a tag id");
      roles.reference_id = t["reference_id"].get<int>();
    }
    obs.tags = roles;
  }
  return obs;
}

}  // namespace

Observations ParseObservations(const std::string& json_text, const std::string& what) {
  return GuardJson(what, [&] { return ParseObservationsUnguarded(json_text, what); });
}

Observations ReadObservations(const std::string& path) { return ParseObservations(ReadTextFile(path), path); }

std::string ObservationsToJson(const Observations& obs) {
  Json j;
  j["format"] = "rigrecon.observations/1";
  j["cameras"] = Json::array();
  for (const auto& c : obs.cameras) {
    Json cj;
    cj["id"] = c.id;
    if (c.width > 0 && c.height > 0) cj["image_size"] = {c.width, c.height};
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
  if (obs.tags) {
    j["tags"] = {{"object_ids", obs.tags->object_ids}, {"world_ids", obs.tags->world_ids}};
    if (obs.tags->reference_id) j["tags"]["reference_id"] = *obs.tags->reference_id;
  }
  return DumpJson(j, 1) + "\n";
}

void WriteObservations(const Observations& obs, const std::string& path) { WriteTextFile(path, ObservationsToJson(obs)); }

}  // namespace rigrecon::io
