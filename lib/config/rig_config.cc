#include "config/rig_config.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "common/check.h"

namespace rigrecon::config {
namespace fs = std::filesystem;
namespace {

template <class T>
T Get(const YAML::Node& node, const char* key, const T& fallback, const std::string& where) {
  const YAML::Node v = node[key];
  if (!v || v.IsNull()) return fallback;
  try {
    return v.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(where + "." + key + ": cannot read '" + YAML::Dump(v) + "' as the expected type");
  }
}

std::vector<int> GetInts(const YAML::Node& node, const char* key, const std::string& where) {
  const YAML::Node v = node[key];
  if (!v || v.IsNull()) return {};
  if (!v.IsSequence()) throw InputError(where + "." + key + ": expected a list of integers");
  std::vector<int> out;
  for (const auto& e : v) {
    try {
      out.push_back(e.as<int>());
    } catch (const YAML::Exception&) {
      throw InputError(where + "." + key + ": '" + YAML::Dump(e) + "' is not an integer");
    }
  }
  return out;
}

std::string Resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty()) return p;
  if (p.rfind("/dev/", 0) == 0) return p;
  fs::path path(p);
  if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
  return (fs::path(base_dir) / path).lexically_normal().string();
}

void CheckKnownKeys(const YAML::Node& node, const std::set<std::string>& known, const std::string& where) {
  if (!node || !node.IsMap()) return;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key) == 0) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(where + ": unknown key '" + key + "' (known: " + list + ")");
    }
  }
}

}  // namespace

void DetectorConfig::Check() const {
  static const std::set<std::string> kFamilies = {"tag16h5", "tag25h9", "tag36h10", "tag36h11", "tagCircle21h7",
                                                  "tagCircle49h12", "tagCustom48h12", "tagStandard41h12",
                                                  "tagStandard52h13"};
  if (kFamilies.count(family) == 0) throw InputError("detector.family: unknown tag family '" + family + "'");
  // Upper bounds: what libapriltag can take (lib/capture/tag_detector.h, SECURITY.md).
  if (!(quad_decimate >= 1.0 && quad_decimate <= 32.0)) throw InputError("detector.quad_decimate must be in 1..32");
  if (!(quad_sigma >= 0.0 && quad_sigma <= 10.0)) throw InputError("detector.quad_sigma must be in 0..10");
  if (nthreads < 1 || nthreads > 64) throw InputError("detector.nthreads must be in 1..64");
  if (!(decode_sharpening >= 0.0)) throw InputError("detector.decode_sharpening must be >= 0");
  if (max_hamming < 0 || max_hamming > 3) throw InputError("detector.max_hamming must be in 0..3");
  if (!(min_decision_margin >= 0.0)) throw InputError("detector.min_decision_margin must be >= 0");
}

void CameraConfig::Check() const {
  const std::string w = "camera '" + id + "'";
  if (id.empty()) throw InputError("camera without an id");
  for (char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) {
      throw InputError(w + ": id may only contain letters, digits, '_', '-' and '.' (it is part of channel names)");
    }
  }
  if (backend != "images" && backend != "video" && backend != "v4l2") {
    throw InputError(w + ": backend must be images, video or v4l2, not '" + backend + "'");
  }
  if (source.empty()) throw InputError(w + ": source is required");
  if (!(fps > 0 && fps <= 1000)) throw InputError(w + ": fps must be in (0, 1000]");
  if (rate != "realtime" && rate != "max") throw InputError(w + ": rate must be realtime or max");
  if (width <= 0 || height <= 0) throw InputError(w + ": width and height must be positive");
  if (width > 16384 || height > 16384) throw InputError(w + ": width and height must be <= 16384");
  // Camera clock minus rig clock: clocks a day apart are not one rig (an absurd offset made the synchroniser
  // walk its grid across the difference, SECURITY.md).
  if (clock_offset_us < -86'400'000'000 || clock_offset_us > 86'400'000'000) {
    throw InputError(w + ": clock_offset_us must be within +-86400000000 (one day)");
  }
  CheckIntrinsicsFile();
  if (pixel_format != "GREY" && pixel_format != "YUYV" && pixel_format != "MJPG" && pixel_format != "MJPEG") {
    throw InputError(w + ": pixel_format must be GREY, YUYV or MJPG");
  }
}

void CameraConfig::CheckIntrinsicsFile() const {
  if (intrinsics.empty()) return;
  const std::string w = "camera '" + id + "': intrinsics file '" + intrinsics + "'";
  std::error_code ec;
  const fs::file_status st = fs::status(intrinsics, ec);
  if (ec || !fs::exists(st)) throw InputError(w + " does not exist");
  if (!fs::is_regular_file(st)) throw InputError(w + " is not a regular file");
  std::ifstream in(intrinsics);
  if (!in || in.peek() == std::ifstream::traits_type::eof()) {
    throw InputError(w + (in ? " is empty" : " cannot be read"));
  }
}

void ReconstructConfig::Check() const {
  if (window < 14) throw InputError("reconstruct.window must be >= 14 (the trigonometric step needs 14 frames, docs/math.md §A.2)");
  if (step < 1) throw InputError("reconstruct.step must be >= 1");
  if (period_us <= 0) throw InputError("reconstruct.period_us must be positive");
  if (sync_tolerance_us <= 0) throw InputError("reconstruct.sync_tolerance_us must be positive");
  // Upper and lower bounds of what a rig can mean (SECURITY.md "Configuration"): 1 kHz .. 0.1 Hz.
  if (period_us < 1000 || period_us > 10'000'000) throw InputError("reconstruct.period_us must be in 1000..10000000");
  if (sync_tolerance_us > 10'000'000) throw InputError("reconstruct.sync_tolerance_us must be <= 10000000");
  if (window > 10000) throw InputError("reconstruct.window must be <= 10000");
  if (keyframe_history > 100000) throw InputError("reconstruct.keyframe_history must be <= 100000");
  if (max_buffer_frames > 100000) throw InputError("reconstruct.max_buffer_frames must be <= 100000");
  if (keyframe_history < window) throw InputError("reconstruct.keyframe_history must be >= window");
  if (max_buffer_frames < 4) throw InputError("reconstruct.max_buffer_frames must be >= 4");
}

const CameraConfig* RigConfig::FindCamera(const std::string& id) const {
  for (const auto& c : cameras) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

std::set<std::string> RigConfig::CameraIds() const {
  std::set<std::string> ids;
  for (const auto& c : cameras) ids.insert(c.id);
  return ids;
}

void RigConfig::Check() const {
  if (lcm.url.empty()) throw InputError("lcm.url is empty");
  detector.Check();
  std::set<std::string> ids;
  for (const auto& c : cameras) {
    c.Check();
    if (!ids.insert(c.id).second) throw InputError("camera id '" + c.id + "' appears twice");
  }
  std::set<int> roles;
  for (int id : tags.object_ids) {
    if (id < 0) throw InputError("tags.object_ids: negative id");
    if (!roles.insert(id).second) throw InputError("tags: id " + std::to_string(id) + " listed twice");
  }
  for (int id : tags.world_ids) {
    if (id < 0) throw InputError("tags.world_ids: negative id");
    if (!roles.insert(id).second) throw InputError("tags: id " + std::to_string(id) + " is both an object and a world tag, or listed twice");
  }
  if (tags.reference_id && *tags.reference_id < 0) throw InputError("tags.reference_id: negative id");
  if (tags.reference_id && roles.count(*tags.reference_id) && std::count(tags.object_ids.begin(), tags.object_ids.end(), *tags.reference_id)) {
    throw InputError("tags.reference_id " + std::to_string(*tags.reference_id) + " is an object tag: the reference plane must be static");
  }
  reconstruct.Check();
}

RigConfig ParseRigConfig(const std::string& yaml_text, const std::string& base_dir, const std::string& what) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": invalid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(what + ": top level is not a mapping");
  try {
    CheckKnownKeys(root, {"rig", "lcm", "tags", "detector", "cameras", "reconstruct"}, what);
    RigConfig cfg;
    cfg.name = Get<std::string>(root, "rig", "", what);
    if (const YAML::Node n = root["lcm"]) {
      CheckKnownKeys(n, {"url", "channel_prefix", "channel_suffix"}, what + ": lcm");
      cfg.lcm.url = Get(n, "url", cfg.lcm.url, "lcm");
      cfg.lcm.channel_prefix = Get<std::string>(n, "channel_prefix", "", "lcm");
      cfg.lcm.channel_suffix = Get<std::string>(n, "channel_suffix", "", "lcm");
    }
    if (const YAML::Node n = root["tags"]) {
      CheckKnownKeys(n, {"family", "object_ids", "world_ids", "reference_id", "object_tag_size", "world_tag_size"}, what + ": tags");
      cfg.tags.family = Get(n, "family", cfg.tags.family, "tags");
      cfg.tags.object_ids = GetInts(n, "object_ids", "tags");
      cfg.tags.world_ids = GetInts(n, "world_ids", "tags");
      if (n["reference_id"] && !n["reference_id"].IsNull()) cfg.tags.reference_id = Get(n, "reference_id", 0, "tags");
      cfg.tags.object_tag_size = Get(n, "object_tag_size", 0.0, "tags");
      cfg.tags.world_tag_size = Get(n, "world_tag_size", 0.0, "tags");
    }
    cfg.detector.family = cfg.tags.family;
    if (const YAML::Node n = root["detector"]) {
      CheckKnownKeys(n, {"family", "quad_decimate", "quad_sigma", "nthreads", "refine_edges", "decode_sharpening",
                         "max_hamming", "min_decision_margin"}, what + ": detector");
      DetectorConfig& d = cfg.detector;
      d.family = Get(n, "family", d.family, "detector");
      d.quad_decimate = Get(n, "quad_decimate", d.quad_decimate, "detector");
      d.quad_sigma = Get(n, "quad_sigma", d.quad_sigma, "detector");
      d.nthreads = Get(n, "nthreads", d.nthreads, "detector");
      d.refine_edges = Get(n, "refine_edges", d.refine_edges, "detector");
      d.decode_sharpening = Get(n, "decode_sharpening", d.decode_sharpening, "detector");
      d.max_hamming = Get(n, "max_hamming", d.max_hamming, "detector");
      d.min_decision_margin = Get(n, "min_decision_margin", d.min_decision_margin, "detector");
    }
    if (const YAML::Node n = root["cameras"]) {
      if (!n.IsSequence()) throw InputError(what + ": cameras must be a list");
      for (const auto& c : n) {
        CameraConfig cam;
        cam.id = Get<std::string>(c, "id", "", "cameras[]");
        const std::string w = "cameras[" + cam.id + "]";
        CheckKnownKeys(c, {"id", "backend", "source", "timestamps", "fps", "rate", "loop", "width", "height",
                           "pixel_format", "intrinsics", "clock_offset_us"}, what + ": " + w);
        cam.backend = Get(c, "backend", cam.backend, w);
        cam.source = Get<std::string>(c, "source", "", w);
        if (cam.backend != "v4l2") cam.source = Resolve(base_dir, cam.source);
        cam.timestamps = Resolve(base_dir, Get<std::string>(c, "timestamps", "", w));
        cam.fps = Get(c, "fps", cam.fps, w);
        cam.rate = Get(c, "rate", cam.rate, w);
        cam.loop = Get(c, "loop", cam.loop, w);
        cam.width = Get(c, "width", cam.width, w);
        cam.height = Get(c, "height", cam.height, w);
        cam.pixel_format = Get(c, "pixel_format", cam.pixel_format, w);
        cam.intrinsics = Resolve(base_dir, Get<std::string>(c, "intrinsics", "", w));
        cam.clock_offset_us = Get<int64_t>(c, "clock_offset_us", 0, w);
        cfg.cameras.push_back(cam);
      }
    }
    if (const YAML::Node n = root["reconstruct"]) {
      CheckKnownKeys(n, {"window", "step", "period_us", "sync_tolerance_us", "keyframe_history", "refine",
                         "max_buffer_frames"}, what + ": reconstruct");
      ReconstructConfig& r = cfg.reconstruct;
      r.window = Get(n, "window", r.window, "reconstruct");
      r.step = Get(n, "step", r.step, "reconstruct");
      r.period_us = Get<int64_t>(n, "period_us", r.period_us, "reconstruct");
      r.sync_tolerance_us = Get<int64_t>(n, "sync_tolerance_us", r.sync_tolerance_us, "reconstruct");
      r.keyframe_history = Get(n, "keyframe_history", std::max(r.keyframe_history, r.window), "reconstruct");
      r.refine = Get(n, "refine", r.refine, "reconstruct");
      r.max_buffer_frames = Get(n, "max_buffer_frames", r.max_buffer_frames, "reconstruct");
    }
    cfg.Check();
    return cfg;
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": " + e.what());
  }
}

RigConfig LoadRigConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open rig config '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  RigConfig cfg = ParseRigConfig(ss.str(), fs::absolute(fs::path(path)).parent_path().string(), path);
  cfg.path = path;
  return cfg;
}

std::string RigConfigToYaml(const RigConfig& c) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "rig" << YAML::Value << c.name;
  out << YAML::Key << "lcm" << YAML::Value << YAML::BeginMap << YAML::Key << "url" << YAML::Value << c.lcm.url
      << YAML::Key << "channel_prefix" << YAML::Value << c.lcm.channel_prefix << YAML::Key << "channel_suffix"
      << YAML::Value << c.lcm.channel_suffix << YAML::EndMap;
  out << YAML::Key << "tags" << YAML::Value << YAML::BeginMap << YAML::Key << "family" << YAML::Value << c.tags.family
      << YAML::Key << "object_ids" << YAML::Value << YAML::Flow << c.tags.object_ids << YAML::Key << "world_ids"
      << YAML::Value << YAML::Flow << c.tags.world_ids;
  if (c.tags.reference_id) out << YAML::Key << "reference_id" << YAML::Value << *c.tags.reference_id;
  out << YAML::Key << "object_tag_size" << YAML::Value << c.tags.object_tag_size << YAML::Key << "world_tag_size"
      << YAML::Value << c.tags.world_tag_size << YAML::EndMap;
  const DetectorConfig& d = c.detector;
  out << YAML::Key << "detector" << YAML::Value << YAML::BeginMap << YAML::Key << "quad_decimate" << YAML::Value
      << d.quad_decimate << YAML::Key << "quad_sigma" << YAML::Value << d.quad_sigma << YAML::Key << "nthreads"
      << YAML::Value << d.nthreads << YAML::Key << "refine_edges" << YAML::Value << d.refine_edges << YAML::Key
      << "decode_sharpening" << YAML::Value << d.decode_sharpening << YAML::Key << "max_hamming" << YAML::Value
      << d.max_hamming << YAML::Key << "min_decision_margin" << YAML::Value << d.min_decision_margin << YAML::EndMap;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const auto& cam : c.cameras) {
    out << YAML::BeginMap << YAML::Key << "id" << YAML::Value << cam.id << YAML::Key << "backend" << YAML::Value
        << cam.backend << YAML::Key << "source" << YAML::Value << cam.source;
    if (!cam.timestamps.empty()) out << YAML::Key << "timestamps" << YAML::Value << cam.timestamps;
    out << YAML::Key << "fps" << YAML::Value << cam.fps << YAML::Key << "rate" << YAML::Value << cam.rate << YAML::Key
        << "loop" << YAML::Value << cam.loop;
    if (cam.backend == "v4l2") {
      out << YAML::Key << "width" << YAML::Value << cam.width << YAML::Key << "height" << YAML::Value << cam.height
          << YAML::Key << "pixel_format" << YAML::Value << cam.pixel_format;
    }
    if (!cam.intrinsics.empty()) out << YAML::Key << "intrinsics" << YAML::Value << cam.intrinsics;
    out << YAML::Key << "clock_offset_us" << YAML::Value << cam.clock_offset_us << YAML::EndMap;
  }
  out << YAML::EndSeq;
  const ReconstructConfig& r = c.reconstruct;
  out << YAML::Key << "reconstruct" << YAML::Value << YAML::BeginMap << YAML::Key << "window" << YAML::Value
      << r.window << YAML::Key << "step" << YAML::Value << r.step << YAML::Key << "period_us" << YAML::Value
      << r.period_us << YAML::Key << "sync_tolerance_us" << YAML::Value << r.sync_tolerance_us << YAML::Key
      << "keyframe_history" << YAML::Value << r.keyframe_history << YAML::Key << "refine" << YAML::Value << r.refine
      << YAML::Key << "max_buffer_frames" << YAML::Value << r.max_buffer_frames << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace rigrecon::config
