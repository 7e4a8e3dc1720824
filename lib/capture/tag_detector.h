// AprilTag detection for the capture daemon: a thin RAII wrapper over libapriltag 3.3.0 with every detector
// parameter configurable, plus the two filters the daemon applies (max Hamming, min decision margin).
// Pixel coordinates of the detections: rigrecon's pixel convention, docs/formats.md (libapriltag's own).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "config/detector_config.h"

namespace rigrecon::capture {

// The detector's options are the rig YAML's `detector:` section: one struct (config/detector_config.h).
using DetectorOptions = config::DetectorConfig;

struct TagDetection {
  int id = 0;
  int hamming = 0;
  float decision_margin = 0.0f;
  std::array<double, 2> center{};                  // px, image frame
  std::array<std::array<double, 2>, 4> corners{};  // px, libapriltag order (p[0] bottom-left, counter-clockwise)
};

class TagDetector {
 public:
  explicit TagDetector(const DetectorOptions& options);  // throws InputError for bad options
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detects tags in an 8-bit single-channel image (CV_8UC1, any stride; not copied). The filters of the options
  // are applied; the order is libapriltag's. An image options().CheckImageSize() refuses gives no detections
  // (callers drop such frames with that reason).
  std::vector<TagDetection> Detect(const cv::Mat& gray);
  const DetectorOptions& options() const { return options_; }

 private:
  struct Impl;
  DetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rigrecon::capture
