#include "capture/tag_detector.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include "common/check.h"

namespace rigrecon::capture {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr FamilyEntry kFamilies[] = {
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

const FamilyEntry* FindFamily(const std::string& name) {
  for (const auto& f : kFamilies) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

}  // namespace

std::vector<std::string> TagFamilyNames() {
  std::vector<std::string> names;
  for (const auto& f : kFamilies) names.emplace_back(f.name);
  return names;
}

void DetectorOptions::Check() const {
  if (FindFamily(family) == nullptr) {
    std::ostringstream os;
    os << "detector: unknown tag family '" << family << "' (known:";
    for (const auto& n : TagFamilyNames()) os << ' ' << n;
    os << ')';
    throw InputError(os.str());
  }
  if (!std::isfinite(quad_decimate) || quad_decimate < 1.0) {
    throw InputError("detector: quad_decimate must be >= 1 (got " + std::to_string(quad_decimate) + ")");
  }
  if (!std::isfinite(quad_sigma)) throw InputError("detector: quad_sigma must be finite");
  if (nthreads < 1 || nthreads > 64) {
    throw InputError("detector: nthreads must be in 1..64 (got " + std::to_string(nthreads) + ")");
  }
  if (!std::isfinite(decode_sharpening) || decode_sharpening < 0.0) {
    throw InputError("detector: decode_sharpening must be >= 0");
  }
  if (max_hamming < 0 || max_hamming > 3) {
    throw InputError("detector: max_hamming must be in 0..3 (got " + std::to_string(max_hamming) + ")");
  }
  if (!std::isfinite(min_decision_margin)) throw InputError("detector: min_decision_margin must be finite");
}

struct TagDetector::Impl {
  const FamilyEntry* entry = nullptr;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
};

TagDetector::TagDetector(const DetectorOptions& options) : options_(options), impl_(std::make_unique<Impl>()) {
  options_.Check();
  impl_->entry = FindFamily(options_.family);
  impl_->family = impl_->entry->create();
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
  if (impl_->family != nullptr) impl_->entry->destroy(impl_->family);
}

std::vector<TagDetection> TagDetector::Detect(const cv::Mat& gray) {
  RIGRECON_CHECK(gray.type() == CV_8UC1) << "TagDetector::Detect needs CV_8UC1, got type " << gray.type();
  std::vector<TagDetection> out;
  if (gray.empty()) return out;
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
