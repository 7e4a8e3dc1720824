#include "capture/tag_detector.h"

#include <algorithm>
#include <cmath>

#include <apriltag/apriltag.h>
#include "common/check.h"
#include "tagfamily/tag_family.h"

namespace rigrecon::capture {

struct TagDetector::Impl {
  std::unique_ptr<tagfamily::Family> owner;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
};

TagDetector::TagDetector(const DetectorOptions& options) : options_(options), impl_(std::make_unique<Impl>()) {
  options_.Check();
  impl_->owner = std::make_unique<tagfamily::Family>(options_.family);
  impl_->family = impl_->owner->get();
  impl_->detector = apriltag_detector_create();
  RIGRECON_CHECK(impl_->family != nullptr && impl_->detector != nullptr);
  // libapriltag's own default (apriltag_detector_add_family) decodes up to 2 corrected bits; we keep that
  // table (so the detections are the library's) and filter by max_hamming afterwards; 3 needs a larger table.
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, std::max(2, options_.max_hamming));
  impl_->detector->quad_decimate = static_cast<float>(options_.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(options_.quad_sigma);
  impl_->detector->nthreads = options_.nthreads;
  impl_->detector->refine_edges = options_.refine_edges;
  impl_->detector->decode_sharpening = options_.decode_sharpening;
}

TagDetector::~TagDetector() {
  if (impl_->detector != nullptr) apriltag_detector_destroy(impl_->detector);
}

std::vector<TagDetection> TagDetector::Detect(const cv::Mat& gray) {
  RIGRECON_CHECK(gray.type() == CV_8UC1) << "TagDetector::Detect needs CV_8UC1, got type " << gray.type();
  std::vector<TagDetection> out;
  if (gray.empty() || !options_.CheckImageSize(gray.cols, gray.rows).empty()) return out;
  image_u8_t image{.width = gray.cols, .height = gray.rows, .stride = static_cast<int32_t>(gray.step[0]),
                   .buf = const_cast<uint8_t*>(gray.ptr<uint8_t>())};
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &image);
  const int n = zarray_size(detections);
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(detections, i, &det);
    if (det->hamming > options_.max_hamming || det->decision_margin < options_.min_decision_margin) continue;
    TagDetection d;
    d.id = det->id;
    d.hamming = det->hamming;
    d.decision_margin = det->decision_margin;
    d.center = {det->c[0], det->c[1]};
    for (int k = 0; k < 4; ++k) d.corners[static_cast<std::size_t>(k)] = {det->p[k][0], det->p[k][1]};
    out.push_back(d);
  }
  apriltag_detections_destroy(detections);
  return out;
}

}  // namespace rigrecon::capture
