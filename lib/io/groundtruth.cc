#include "io/groundtruth.h"

#include <climits>
#include <tuple>

#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::io {
namespace {

std::map<std::string, Eigen::Vector3d> PointsFromJson(const Json& j, const std::string& what) {
  std::map<std::string, Eigen::Vector3d> out;
  if (j.is_null()) return out;
  if (!j.is_object()) throw InputError(what + " is not an object");
  for (const auto& [id, p] : j.items()) out[id] = JsonToVector(p, 3, what + " '" + id + "'");
  return out;
}

Json PointsToJson(const std::map<std::string, Eigen::Vector3d>& points) {
  Json j = Json::object();
  for (const auto& [id, p] : points) j[id] = VectorToJson(p);
  return j;
}

std::vector<int> IntsFromJson(const Json& j, const std::string& what) {
  std::vector<int> out;
  if (j.is_null()) return out;
  if (!j.is_array()) throw InputError(what + " is not an array");
  for (const auto& v : j) {
    const bool id = v.is_number_integer() && (v.is_number_unsigned() ? v.get<uint64_t>() <= INT32_MAX
                                                                     : v.get<int64_t>() >= 0 && v.get<int64_t>() <= INT32_MAX);
    if (!id) {
      throw InputError(what + ": not a tag id (an integer in 0..2^31-1)");
    }
    out.push_back(v.get<int>());
  }
  return out;
}

}  // namespace

const TruthCamera* GroundTruth::FindCamera(const std::string& id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

static GroundTruth ParseGroundTruthUnguarded(const std::string& json_text, const std::string& what) {
  const Json j = ParseJson(json_text, what);
  RequireFormat(j, "rigrecon.groundtruth/1", what);
  GroundTruth gt;
  gt.units = j.value("units", std::string("m"));
  if (j.contains("axis")) gt.axis = JsonToVector(j["axis"], 3, what + ": axis");
  if (j.contains("plane_basis")) gt.plane_basis = JsonToMatrix(j["plane_basis"], 3, 2, what + ": plane_basis");
  if (!j.contains("cameras") || !j["cameras"].is_array()) throw InputError(what + ": missing \"cameras\" array");
  for (const auto& c : j["cameras"]) {
    TruthCamera cam;
    if (!c.contains("id") || !c["id"].is_string()) throw InputError(what + ": camera without a string \"id\"");
    cam.id = c["id"].get<std::string>();
    const std::string cw = what + ": camera '" + cam.id + "'";
    cam.model = c.value("model", std::string("perspective"));
    if (cam.model != "perspective" && cam.model != "affine") throw InputError(cw + ": model must be perspective or affine");
    if (c.contains("image_size")) {
      std::tie(cam.width, cam.height) = JsonToImageSize(c["image_size"], cw + " image_size");
    }
    if (c.contains("K") && !c["K"].is_null()) cam.K = JsonToVector(c["K"], 4, cw + " K");
    if (c.contains("T_camera_world") && !c["T_camera_world"].is_null()) {
      cam.T_camera_world = JsonToMatrix(c["T_camera_world"], 4, 4, cw + " T_camera_world");
    }
    if (c.contains("P_affine") && !c["P_affine"].is_null()) cam.P_affine = JsonToMatrix(c["P_affine"], 2, 4, cw + " P_affine");
    cam.clock_offset_us = c.value("clock_offset_us", int64_t{0});
    if (c.contains("distortion") && !c["distortion"].is_null()) cam.distortion = ParseDistortionJson(c["distortion"], cw);
    if (cam.model == "perspective" && (!cam.K || !cam.T_camera_world)) throw InputError(cw + ": perspective camera needs K and T_camera_world");
    if (cam.model == "affine" && !cam.P_affine) throw InputError(cw + ": affine camera needs P_affine");
    gt.cameras.push_back(std::move(cam));
  }
  if (j.contains("object")) {
    const Json& o = j["object"];
    gt.object_tag_ids = IntsFromJson(o.value("tag_ids", Json()), what + ": object.tag_ids");
    gt.object_tag_size = o.value("tag_size", 0.0);
    gt.object_points = PointsFromJson(o.value("points", Json()), what + ": object.points");
    if (o.contains("frames")) {
      for (const auto& f : o["frames"]) {
        TruthObjectFrame fr;
        fr.utime = JsonToUtime(f.at("utime"), what + ": object frame");
        fr.angle = f.value("angle", 0.0);
        if (f.contains("t")) fr.t = JsonToVector(f["t"], 2, what + ": object frame t");
        if (f.contains("T_world_object")) fr.T_world_object = JsonToMatrix(f["T_world_object"], 4, 4, what + ": T_world_object");
        gt.object_frames.push_back(fr);
      }
    }
  }
  if (j.contains("world")) {
    const Json& w = j["world"];
    gt.world_tag_ids = IntsFromJson(w.value("tag_ids", Json()), what + ": world.tag_ids");
    if (w.contains("reference_tag") && !w["reference_tag"].is_null()) {
      if (!w["reference_tag"].is_number_integer() || w["reference_tag"].get<int64_t>() < 0 ||
          w["reference_tag"].get<int64_t>() > INT32_MAX) throw InputError(what + ": world.reference_tag must be a tag id >= 0");
      gt.reference_tag = w["reference_tag"].get<int>();
    }
    gt.world_tag_size = w.value("tag_size", 0.0);
    gt.world_points = PointsFromJson(w.value("points", Json()), what + ": world.points");
  }
  return gt;
}

GroundTruth ParseGroundTruth(const std::string& json_text, const std::string& what) {
  return GuardJson(what, [&] { return ParseGroundTruthUnguarded(json_text, what); });
}

GroundTruth ReadGroundTruth(const std::string& path) { return ParseGroundTruth(ReadTextFile(path), path); }

std::string GroundTruthToJson(const GroundTruth& gt) {
  Json j;
  j["format"] = "rigrecon.groundtruth/1";
  j["units"] = gt.units;
  j["axis"] = VectorToJson(gt.axis);
  j["plane_basis"] = MatrixToJson(gt.plane_basis);
  j["cameras"] = Json::array();
  for (const auto& c : gt.cameras) {
    Json cj;
    cj["id"] = c.id;
    cj["model"] = c.model;
    cj["image_size"] = {c.width, c.height};
    if (c.K) cj["K"] = VectorToJson(*c.K);
    if (c.T_camera_world) cj["T_camera_world"] = MatrixToJson(*c.T_camera_world);
    if (c.P_affine) cj["P_affine"] = MatrixToJson(*c.P_affine);
    cj["clock_offset_us"] = c.clock_offset_us;
    if (c.distortion.model != camera::DistortionModel::kNone) cj["distortion"] = DistortionToJson(c.distortion);
    j["cameras"].push_back(cj);
  }
  Json o;
  o["tag_ids"] = gt.object_tag_ids;
  o["tag_size"] = gt.object_tag_size;
  o["points"] = PointsToJson(gt.object_points);
  o["frames"] = Json::array();
  for (const auto& f : gt.object_frames) {
    o["frames"].push_back({{"utime", f.utime}, {"angle", f.angle}, {"t", VectorToJson(f.t)},
                           {"T_world_object", MatrixToJson(f.T_world_object)}});
  }
  j["object"] = o;
  Json w;
  w["tag_ids"] = gt.world_tag_ids;
  w["reference_tag"] = gt.reference_tag ? Json(*gt.reference_tag) : Json();
  w["tag_size"] = gt.world_tag_size;
  w["points"] = PointsToJson(gt.world_points);
  j["world"] = w;
  return DumpJson(j, 1) + "\n";
}

void WriteGroundTruth(const GroundTruth& gt, const std::string& path) { WriteTextFile(path, GroundTruthToJson(gt)); }

}  // namespace rigrecon::io
