#include "synth/test_util.h"

#include <apriltag/apriltag.h>

#include "common/check.h"
#include "synth/tag_family.h"

namespace rigrecon::synth::testing {

std::vector<Detection> Detect(const cv::Mat& grey, double quad_decimate, const std::string& family_name) {
  RIGRECON_CHECK(grey.type() == CV_8U && grey.isContinuous());
  TagFamily family(family_name);
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, family.get());
  td->quad_decimate = static_cast<float>(quad_decimate);
  td->quad_sigma = 0;
  td->refine_edges = 1;
  td->decode_sharpening = 0.25;
  td->nthreads = 1;
  image_u8_t im{grey.cols, grey.rows, grey.cols, const_cast<uint8_t*>(grey.ptr<uint8_t>())};
  zarray_t* dets = apriltag_detector_detect(td, &im);
  std::vector<Detection> out;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    Detection det;
    det.id = d->id;
    det.hamming = d->hamming;
    det.margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) det.corners[k] = Eigen::Vector2d(d->p[k][0], d->p[k][1]);
    det.center = Eigen::Vector2d(d->c[0], d->c[1]);
    out.push_back(det);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  return out;
}

std::map<std::string, Eigen::Vector3d> WorldPoints(const Scene& scene, const Eigen::Isometry3d& T_world_object) {
  std::map<std::string, Eigen::Vector3d> out;
  for (const auto& tag : scene.object_tags) {
    for (int k = 0; k < 5; ++k) out[PointId(tag.id, k)] = T_world_object * tag.T_parent_tag * tag.PointInTag(k);
  }
  for (const auto& tag : scene.world_tags) {
    for (int k = 0; k < 5; ++k) out[PointId(tag.id, k)] = tag.T_parent_tag * tag.PointInTag(k);
  }
  return out;
}

}  // namespace rigrecon::synth::testing
