#include "config/rig_config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "camera/calibration_io.h"
#include "common/check.h"
#include "tagfamily/tag_family.h"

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

// "<file>[#camN]": the file resolved, the camchain entry kept.
std::string ResolveIntrinsics(const std::string& base_dir, const std::string& p) {
  const size_t hash = p.rfind('#');
  if (hash == std::string::npos) return Resolve(base_dir, p);
  return Resolve(base_dir, p.substr(0, hash)) + p.substr(hash);
}

// The camera model of `cam.intrinsics` (docs/formats.md "Calibration files"); errors name the camera's key
// and the calibration file's field. A v4l2 camera's requested size must match the calibrated one.
std::optional<camera::CameraModel> LoadIntrinsics(const CameraConfig& cam, const std::string& where) {
  if (cam.intrinsics.empty()) return std::nullopt;
  const size_t hash = cam.intrinsics.rfind('#');
  const std::string file = hash == std::string::npos ? cam.intrinsics : cam.intrinsics.substr(0, hash);
  const std::string entry = hash == std::string::npos ? "" : cam.intrinsics.substr(hash + 1);
  camera::CameraModel model;
  try {
    model = camera::ReadCameraCalibration(file, entry);
  } catch (const InputError& e) {
    throw InputError(where + ".intrinsics: " + e.what());
  }
  if (cam.backend == "v4l2" && model.image_size[0] > 0 &&
      (model.image_size[0] != cam.width || model.image_size[1] != cam.height)) {
    throw InputError(where + ".intrinsics: " + file + ": calibrated for " + std::to_string(model.image_size[0]) + "x" +
                     std::to_string(model.image_size[1]) + " px, but the camera is configured for " +
                     std::to_string(cam.width) + "x" + std::to_string(cam.height));
  }
  return model;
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

// ---- The reconstruction service's live parameters (reconstruct: beyond the window; docs/formats.md). One list
// of the fields gives the known keys, the parsing and the printing.
#define RIGRECON_RECONSTRUCT_SERVICE_FIELDS(X)                                                                  \
  X(keyframe_min_coverage) X(sync_max_delay_us) X(backwards_tolerance_us) X(merge_max_rms_px)                 \
  X(merge_max_camera_rel) X(merge_min_windows_for_gate) X(reanchor_rms_ratio) X(reanchor_min_rig_rms_px)       \
  X(merge_camera_jump_factor) X(merge_camera_jump_floor_px)                                                   \
  X(refplane_period_us) X(refplane_max_object_frames) X(status_period_us) X(max_trajectory_frames) X(warm_start) \
  X(live_async_solve) X(live_refine_budget_ms) X(live_solver_threads) X(live_background_nice)
#define RIGRECON_REALTIME_SOLVER_FIELDS(X)                                                                     \
  X(planar_max_iterations) X(planar_function_tolerance) X(planar_parameter_tolerance)                         \
  X(refplane_check_visibility) X(refplane_near_plane) X(refplane_near_plane_threshold)                        \
  X(refplane_reweight_max_iterations)
#define RIGRECON_CLOCK_ESTIMATION_FIELDS(X)                                                                    \
  X(estimate) X(period_us) X(verified_period_us) X(history_us) X(min_history_us) X(max_points) X(apply_max_std_us)                   \
  X(apply_min_change_us) X(restart_min_change_us) X(max_offset_us) X(jump_threshold_us)
#define RIGRECON_FIELD_NAME(field) #field,

std::set<std::string> ReconstructKeys() {
  return {"window", "step", "period_us", "sync_tolerance_us", "keyframe_history", "refine", "max_buffer_frames",
          "solver", "clock", RIGRECON_RECONSTRUCT_SERVICE_FIELDS(RIGRECON_FIELD_NAME)};
}

void ParseReconstructService(const YAML::Node& n, ReconstructConfig* r, const std::string& what) {
#define RIGRECON_PARSE_FIELD(field) r->field = Get(n, #field, r->field, "reconstruct");
  RIGRECON_RECONSTRUCT_SERVICE_FIELDS(RIGRECON_PARSE_FIELD)
#undef RIGRECON_PARSE_FIELD
  if (const YAML::Node s = n["solver"]) {
    CheckKnownKeys(s, {RIGRECON_REALTIME_SOLVER_FIELDS(RIGRECON_FIELD_NAME)}, what + ": reconstruct.solver");
#define RIGRECON_PARSE_FIELD(field) r->solver.field = Get(s, #field, r->solver.field, "reconstruct.solver");
    RIGRECON_REALTIME_SOLVER_FIELDS(RIGRECON_PARSE_FIELD)
#undef RIGRECON_PARSE_FIELD
  }
  if (const YAML::Node s = n["clock"]) {
    CheckKnownKeys(s, {RIGRECON_CLOCK_ESTIMATION_FIELDS(RIGRECON_FIELD_NAME)}, what + ": reconstruct.clock");
#define RIGRECON_PARSE_FIELD(field) r->clock.field = Get(s, #field, r->clock.field, "reconstruct.clock");
    RIGRECON_CLOCK_ESTIMATION_FIELDS(RIGRECON_PARSE_FIELD)
#undef RIGRECON_PARSE_FIELD
  }
}

void EmitReconstruct(const ReconstructConfig& r, YAML::Emitter* e) {
  YAML::Emitter& out = *e;
  auto kv = [&out](const char* key, const auto& value) { out << YAML::Key << key << YAML::Value << value; };
  out << YAML::Key << "reconstruct" << YAML::Value << YAML::BeginMap;
  kv("window", r.window);
  kv("step", r.step);
  kv("period_us", r.period_us);
  kv("sync_tolerance_us", r.sync_tolerance_us);
  kv("keyframe_history", r.keyframe_history);
  kv("refine", r.refine);
  kv("max_buffer_frames", r.max_buffer_frames);
#define RIGRECON_EMIT_FIELD(field) kv(#field, r.field);
  RIGRECON_RECONSTRUCT_SERVICE_FIELDS(RIGRECON_EMIT_FIELD)
  out << YAML::Key << "solver" << YAML::Value << YAML::BeginMap;
#undef RIGRECON_EMIT_FIELD
#define RIGRECON_EMIT_FIELD(field) kv(#field, r.solver.field);
  RIGRECON_REALTIME_SOLVER_FIELDS(RIGRECON_EMIT_FIELD)
#undef RIGRECON_EMIT_FIELD
  out << YAML::EndMap;
  out << YAML::Key << "clock" << YAML::Value << YAML::BeginMap;
#define RIGRECON_EMIT_FIELD(field) kv(#field, r.clock.field);
  RIGRECON_CLOCK_ESTIMATION_FIELDS(RIGRECON_EMIT_FIELD)
#undef RIGRECON_EMIT_FIELD
  out << YAML::EndMap << YAML::EndMap;
}

// Throws "<key> must be in [lo, hi] (got v)" unless lo <= v <= hi (and v is finite).
template <class T>
void CheckRange(const char* key, T value, T lo, T hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream os;
    os << key << " must be in [" << lo << ", " << hi << "] (got " << value << ")";
    throw InputError(os.str());
  }
}

}  // namespace

void DetectorConfig::Check() const {
  if (!tagfamily::Known(family)) {
    std::string known;
    for (const auto& n : tagfamily::Names()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("detector.family: unknown tag family '" + family + "' (known: " + known + ")");
  }
  // Upper bounds: what libapriltag can take (detector_config.h, SECURITY.md).
  if (!(quad_decimate >= 1.0 && quad_decimate <= kMaxQuadDecimate)) {
    throw InputError("detector.quad_decimate must be in 1..32 (got " + std::to_string(quad_decimate) + ")");
  }
  if (!std::isfinite(quad_sigma)) throw InputError("detector.quad_sigma must be finite");
  if (!(std::fabs(quad_sigma) <= kMaxQuadSigma)) {
    throw InputError("detector.quad_sigma must be in -10..10 px (got " + std::to_string(quad_sigma) + ")");
  }
  if (nthreads < 1 || nthreads > 64) {
    throw InputError("detector.nthreads must be in 1..64 (got " + std::to_string(nthreads) + ")");
  }
  if (!std::isfinite(decode_sharpening) || decode_sharpening < 0.0) {
    throw InputError("detector.decode_sharpening must be >= 0");
  }
  if (max_hamming < 0 || max_hamming > 3) {
    throw InputError("detector.max_hamming must be in 0..3 (got " + std::to_string(max_hamming) + ")");
  }
  if (!std::isfinite(min_decision_margin) || min_decision_margin < 0.0) {
    throw InputError("detector.min_decision_margin must be >= 0");
  }
}

std::string DetectorConfig::CheckImageSize(int width, int height) const {
  const auto decimated = [this](int n) {
    if (quad_decimate <= 1.0) return n;
    if (quad_decimate == 1.5) return n / 3 * 2;
    return 1 + (n - 1) / static_cast<int>(quad_decimate);
  };
  const int w = width > 0 ? decimated(width) : 0;
  const int h = height > 0 ? decimated(height) : 0;
  // The blur kernel (apriltag.c: ksz = 4 |sigma|, made odd) must fit inside the decimated image.
  int ksz = static_cast<int>(4 * std::fabs(quad_sigma));
  if ((ksz & 1) == 0) ++ksz;
  const int min_side = std::max(kMinDecimatedSide, ksz + 1);
  if (w >= min_side && h >= min_side) return "";
  std::ostringstream os;
  os << "image " << width << "x" << height << " is too small for the detector (" << w << "x" << h
     << " px after quad_decimate " << quad_decimate << ", need >= " << min_side << " px each way)";
  return os.str();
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
  const std::string file = intrinsics.substr(0, intrinsics.rfind('#'));  // "<file>#camN" names a camchain entry
  const std::string w = "camera '" + id + "': intrinsics file '" + file + "'";
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (ec || !fs::exists(st)) throw InputError(w + " does not exist");
  if (!fs::is_regular_file(st)) throw InputError(w + " is not a regular file");
  std::ifstream in(file);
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
  CheckService();
}

void ReconstructConfig::CheckService() const {
  constexpr int64_t kMinute = 60'000'000;  // µs
  if (window > 5000) throw InputError("reconstruct.window must be <= 5000 (the closed form is O(F) per window)");
  CheckRange("reconstruct.step", step, 1, 100'000);
  CheckRange("reconstruct.keyframe_history", keyframe_history, window, 100'000);
  CheckRange("reconstruct.keyframe_min_coverage", keyframe_min_coverage, 0.0, 1.0);
  if (sync_max_delay_us != -1) CheckRange("reconstruct.sync_max_delay_us (-1 = automatic)", sync_max_delay_us, int64_t{0}, kMinute);
  CheckRange("reconstruct.backwards_tolerance_us", backwards_tolerance_us, int64_t{0}, kMinute);
  if (!(merge_max_rms_px > 0)) throw InputError("reconstruct.merge_max_rms_px must be positive");
  CheckRange("reconstruct.merge_max_rms_px", merge_max_rms_px, 0.0, 1000.0);
  if (!(merge_max_camera_rel > 0)) throw InputError("reconstruct.merge_max_camera_rel must be positive");
  CheckRange("reconstruct.merge_max_camera_rel", merge_max_camera_rel, 0.0, 10.0);
  CheckRange("reconstruct.merge_min_windows_for_gate", merge_min_windows_for_gate, 0, 1'000'000);
  if (!(reanchor_rms_ratio >= 0 && reanchor_rms_ratio < 1)) {
    throw InputError("reconstruct.reanchor_rms_ratio must be in [0, 1) (got " + std::to_string(reanchor_rms_ratio) + ")");
  }
  CheckRange("reconstruct.reanchor_min_rig_rms_px", reanchor_min_rig_rms_px, 0.0, 1000.0);
  CheckRange("reconstruct.merge_camera_jump_factor", merge_camera_jump_factor, 1.0, 1000.0);
  CheckRange("reconstruct.merge_camera_jump_floor_px", merge_camera_jump_floor_px, 0.0, 1000.0);
  CheckRange("reconstruct.refplane_period_us", refplane_period_us, int64_t{0}, 60 * kMinute);
  CheckRange("reconstruct.refplane_max_object_frames", refplane_max_object_frames, 0, window);
  CheckRange("reconstruct.status_period_us", status_period_us, int64_t{1000}, kMinute);
  CheckRange("reconstruct.max_trajectory_frames", max_trajectory_frames, int64_t{0}, int64_t{1'000'000'000});
  CheckRange("reconstruct.live_refine_budget_ms", live_refine_budget_ms, 0.0, 10'000.0);
  CheckRange("reconstruct.live_solver_threads", live_solver_threads, 1, 16);
  CheckRange("reconstruct.live_background_nice", live_background_nice, 0, 19);
  solver.Check();
  clock.Check();
}

void ClockEstimationConfig::Check() const {
  constexpr int64_t kSecond = 1'000'000;  // µs
  CheckRange("reconstruct.clock.period_us", period_us, kSecond / 10, 3600 * kSecond);
  CheckRange("reconstruct.clock.verified_period_us", verified_period_us, kSecond / 10, 3600 * kSecond);
  CheckRange("reconstruct.clock.history_us", history_us, kSecond, 600 * kSecond);
  CheckRange("reconstruct.clock.min_history_us", min_history_us, int64_t{0}, history_us);
  CheckRange("reconstruct.clock.max_points", max_points, 1, 1000);
  if (!(apply_max_std_us > 0)) throw InputError("reconstruct.clock.apply_max_std_us must be positive");
  CheckRange("reconstruct.clock.apply_max_std_us", apply_max_std_us, 0.0, 1e7);
  CheckRange("reconstruct.clock.apply_min_change_us", apply_min_change_us, 0.0, 1e7);
  CheckRange("reconstruct.clock.restart_min_change_us", restart_min_change_us, 0.0, 1e7);
  if (!(max_offset_us > 0)) throw InputError("reconstruct.clock.max_offset_us must be positive");
  CheckRange("reconstruct.clock.max_offset_us", max_offset_us, 0.0, 1e7);
  if (!(jump_threshold_us > 0)) throw InputError("reconstruct.clock.jump_threshold_us must be positive");
  CheckRange("reconstruct.clock.jump_threshold_us", jump_threshold_us, 0.0, 1e7);
}

void RealtimeSolverConfig::Check() const {
  CheckRange("reconstruct.solver.planar_max_iterations", planar_max_iterations, 1, 1000);
  if (!(planar_function_tolerance > 0)) throw InputError("reconstruct.solver.planar_function_tolerance must be positive");
  CheckRange("reconstruct.solver.planar_function_tolerance", planar_function_tolerance, 0.0, 0.1);
  if (!(planar_parameter_tolerance > 0)) throw InputError("reconstruct.solver.planar_parameter_tolerance must be positive");
  CheckRange("reconstruct.solver.planar_parameter_tolerance", planar_parameter_tolerance, 0.0, 0.1);
  static const std::set<std::string> kModes = {"none", "iterative", "threshold", "fixed_count"};
  if (kModes.count(refplane_near_plane) == 0) {
    throw InputError("reconstruct.solver.refplane_near_plane must be none, iterative, threshold or fixed_count, not '" +
                     refplane_near_plane + "'");
  }
  CheckRange("reconstruct.solver.refplane_near_plane_threshold", refplane_near_plane_threshold, 0.0, 1.0);
  CheckRange("reconstruct.solver.refplane_reweight_max_iterations", refplane_reweight_max_iterations, 0, 100);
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
        cam.intrinsics = ResolveIntrinsics(base_dir, Get<std::string>(c, "intrinsics", "", w));
        cam.CheckIntrinsicsFile();  // missing / directory / unreadable: named before the reader runs
        cam.model = LoadIntrinsics(cam, w);
        cam.clock_offset_us = Get<int64_t>(c, "clock_offset_us", 0, w);
        cfg.cameras.push_back(cam);
      }
    }
    if (const YAML::Node n = root["reconstruct"]) {
      CheckKnownKeys(n, ReconstructKeys(), what + ": reconstruct");
      ReconstructConfig& r = cfg.reconstruct;
      r.window = Get(n, "window", r.window, "reconstruct");
      r.step = Get(n, "step", r.step, "reconstruct");
      r.period_us = Get<int64_t>(n, "period_us", r.period_us, "reconstruct");
      r.sync_tolerance_us = Get<int64_t>(n, "sync_tolerance_us", r.sync_tolerance_us, "reconstruct");
      r.keyframe_history = Get(n, "keyframe_history", std::max(r.keyframe_history, r.window), "reconstruct");
      r.refine = Get(n, "refine", r.refine, "reconstruct");
      r.max_buffer_frames = Get(n, "max_buffer_frames", r.max_buffer_frames, "reconstruct");
      ParseReconstructService(n, &r, what);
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
  out.SetDoublePrecision(15);  // 0.8, not 0.80000000000000004 (15 digits: every value a person writes survives)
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
  out << YAML::Key << "detector" << YAML::Value << YAML::BeginMap << YAML::Key << "family" << YAML::Value
      << d.family << YAML::Key << "quad_decimate" << YAML::Value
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
  EmitReconstruct(c.reconstruct, &out);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace rigrecon::config
