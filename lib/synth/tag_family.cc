#include "synth/tag_family.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>

#include "common/check.h"

namespace rigrecon::synth {

TagFamily::TagFamily(const std::string& name) : family_(name) {}

TagFamily::~TagFamily() = default;

int TagFamily::total_width() const { return family_.get()->total_width; }
int TagFamily::width_at_border() const { return family_.get()->width_at_border; }
int TagFamily::num_codes() const { return static_cast<int>(family_.get()->ncodes); }

cv::Mat TagFamily::BitImage(int id) const {
  RIGRECON_CHECK(id >= 0 && id < num_codes()) << "tag id " << id << " not in " << name();
  image_u8_t* im = apriltag_to_image(family_.get(), id);
  RIGRECON_CHECK(im != nullptr);
  RIGRECON_CHECK_EQ(im->width, total_width());
  cv::Mat out(im->height, im->width, CV_8U);
  for (int r = 0; r < im->height; ++r) {
    for (int c = 0; c < im->width; ++c) out.at<uint8_t>(r, c) = im->buf[r * im->stride + c];
  }
  image_u8_destroy(im);
  return out;
}

}  // namespace rigrecon::synth
