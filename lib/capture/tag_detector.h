// AprilTag detection for the capture daemon: a thin RAII wrapper over libapriltag 3.3.0 with every detector
// parameter configurable, plus the two filters the daemon applies (max Hamming, min decision margin).
// Pixel convention (whole project, as libapriltag): the centre of the top-left pixel is (0, 0), x right, y down.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace rigrecon::capture {

struct DetectorOptions {
  // libapriltag family name: tag16h5, tag25h9, tag36h10, tag36h11, tagCircle21h7, tagCircle49h12,
  // tagCustom48h12, tagStandard41h12, tagStandard52h13.
  std::string family = "tag36h11";
  double quad_decimate = 2.0;      // 1..kMaxQuadDecimate: quads are found on an image decimated by this factor
  double quad_sigma = 0.0;         // px, |sigma| <= kMaxQuadSigma: Gaussian blur (< 0: sharpening) of the
                                   // segmentation image (0 = none)
  int nthreads = 1;                // >= 1: libapriltag worker threads
  bool refine_edges = true;        // snap quad edges to strong gradients
  double decode_sharpening = 0.25; // >= 0: sharpening of the decoded bits
  int max_hamming = 2;             // 0..3: detections with more corrected bits are dropped (2 = libapriltag's default)
  double min_decision_margin = 0;  // detections with a smaller decision margin are dropped

  void Check() const;  // throws InputError naming the bad parameter

  // libapriltag has no guards of its own (SECURITY.md): tiny images crash its thresholding, a blur kernel wider
  // than the image corrupts the heap. These are the ranges the options and images are held to.
  static constexpr double kMaxQuadDecimate = 32.0;
  static constexpr double kMaxQuadSigma = 10.0;   // kernel 4 sigma + 1 = 41 px
  static constexpr int kMinDecimatedSide = 16;    // px, after decimation

  // "" when libapriltag can take a width x height image with these options, else why not (the frame is then
  // dropped with that reason). Decimation as libapriltag does it: 1.5 -> 2/3 size, else 1 + (n - 1) / floor(f).
  std::string CheckImageSize(int width, int height) const;
};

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

// Names of the families this build of libapriltag provides.
std::vector<std::string> TagFamilyNames();

}  // namespace rigrecon::capture
