// The rig configuration (YAML, docs/formats.md "Rig configuration"): cameras and their frame sources, tag
// roles, detector parameters, LCM URL and channel names, and the reconstruction window. One file configures
// every process of a rig. Loading validates everything and throws rigrecon::InputError naming the file and
// the key; relative paths are resolved against the YAML file's folder.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace rigrecon::config {

struct LcmConfig {
  std::string url = "udpm://239.255.76.67:7667?ttl=1";
  std::string channel_prefix;
  std::string channel_suffix;
};

struct DetectorConfig {
  std::string family = "tag36h11";
  double quad_decimate = 2.0;
  double quad_sigma = 0.0;
  int nthreads = 1;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int max_hamming = 2;              // detections with more corrected bits are dropped (2 = libapriltag's default)
  double min_decision_margin = 0.0; // detections with a lower margin are dropped
  void Check() const;               // throws InputError
};

struct CameraConfig {
  std::string id;
  std::string backend = "images";   // images | video | v4l2
  std::string source;               // folder/glob, video file, or device path (absolute after loading)
  std::string timestamps;           // images: optional file, one utime (µs) per line (absolute path or "")
  double fps = 30.0;                // file backends without timestamps; v4l2: requested rate
  std::string rate = "realtime";    // realtime | max
  bool loop = false;
  int width = 640;                  // v4l2
  int height = 480;                 // v4l2
  std::string pixel_format = "YUYV";// v4l2: GREY | YUYV | MJPG
  std::string intrinsics;           // optional OpenCV calibration YAML (absolute path or "")
  int64_t clock_offset_us = 0;      // this camera's clock minus the rig clock, within +-1 day
  void Check() const;               // throws InputError
  // Throws InputError naming the file unless `intrinsics` is "" or an existing, readable, non-empty regular
  // file (its contents are the camera model's to read).
  void CheckIntrinsicsFile() const;
};

struct TagsConfig {
  std::string family = "tag36h11";
  std::vector<int> object_ids;      // tags on the moving object
  std::vector<int> world_ids;       // static tags
  std::optional<int> reference_id;  // reference-plane tag (its 4 corners)
  double object_tag_size = 0;       // m, optional
  double world_tag_size = 0;        // m, optional
};

struct ReconstructConfig {
  int window = 60;                  // F: synchronised frames per window
  int step = 10;                    // S: solve every S synchronised frames
  int64_t period_us = 33333;        // reference time grid
  int64_t sync_tolerance_us = 40000;// max distance of the bracketing frames
  int keyframe_history = 600;       // synchronised frames kept for keyframe selection
  bool refine = true;
  int max_buffer_frames = 256;      // per camera ring buffer
  void Check() const;               // throws InputError
};

struct RigConfig {
  std::string name;
  std::string path;                 // the file it was loaded from ("" if parsed from text)
  LcmConfig lcm;
  TagsConfig tags;
  DetectorConfig detector;
  std::vector<CameraConfig> cameras;
  ReconstructConfig reconstruct;

  const CameraConfig* FindCamera(const std::string& id) const;
  std::set<std::string> CameraIds() const;
  void Check() const;               // throws InputError
};

RigConfig LoadRigConfig(const std::string& path);
// `base_dir` resolves relative paths.
RigConfig ParseRigConfig(const std::string& yaml_text, const std::string& base_dir, const std::string& what = "rig config");
std::string RigConfigToYaml(const RigConfig& config);

}  // namespace rigrecon::config
