// AprilTag detector parameters: the one options struct of the capture daemon's detector
// (lib/capture/tag_detector.h) and of the rig YAML's `detector:` section (docs/formats.md). Pixel
// convention of the detections: docs/formats.md.
#pragma once

#include <string>

namespace rigrecon::config {

struct DetectorConfig {
  std::string family = "tag36h11";  // a libapriltag family (lib/tagfamily: tagfamily::Names())
  double quad_decimate = 2.0;       // >= 1: quads are found on an image decimated by this factor
  double quad_sigma = 0.0;          // px: Gaussian blur of the segmentation image (0 = none, < 0 sharpens)
  int nthreads = 1;                 // 1..64: libapriltag worker threads
  bool refine_edges = true;         // snap quad edges to strong gradients
  double decode_sharpening = 0.25;  // >= 0: sharpening of the decoded bits
  int max_hamming = 2;              // 0..3: detections with more corrected bits are dropped (2 = libapriltag's default)
  double min_decision_margin = 0.0; // >= 0: detections with a lower decision margin are dropped
  void Check() const;               // throws InputError naming the bad parameter
};

}  // namespace rigrecon::config
