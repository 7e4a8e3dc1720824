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

  // libapriltag has no guards of its own (SECURITY.md): tiny images crash its thresholding, a blur kernel wider
  // than the image corrupts the heap. These are the ranges the options and images are held to.
  static constexpr double kMaxQuadDecimate = 32.0;
  static constexpr double kMaxQuadSigma = 10.0;   // kernel 4 sigma + 1 = 41 px
  static constexpr int kMinDecimatedSide = 16;    // px, after decimation

  // "" when libapriltag can take a width x height image with these options, else why not (the frame is then
  // dropped with that reason). Decimation as libapriltag does it: 1.5 -> 2/3 size, else 1 + (n - 1) / floor(f).
  std::string CheckImageSize(int width, int height) const;
};

}  // namespace rigrecon::config
