#include "synth/tag_family.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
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

namespace rigrecon::synth {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
};

}  // namespace

TagFamily::TagFamily(const std::string& name) : name_(name) {
  for (const auto& e : kFamilies) {
    if (name == e.name) {
      family_ = e.create();
      destroy_ = e.destroy;
      return;
    }
  }
  std::string known;
  for (const auto& n : Names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown tag family '" + name + "' (known: " + known + ")");
}

TagFamily::~TagFamily() {
  if (family_ != nullptr) destroy_(family_);
}

int TagFamily::total_width() const { return family_->total_width; }
int TagFamily::width_at_border() const { return family_->width_at_border; }
int TagFamily::num_codes() const { return static_cast<int>(family_->ncodes); }

cv::Mat TagFamily::BitImage(int id) const {
  RIGRECON_CHECK(id >= 0 && id < num_codes()) << "tag id " << id << " not in " << name_;
  image_u8_t* im = apriltag_to_image(family_, id);
  RIGRECON_CHECK(im != nullptr);
  RIGRECON_CHECK_EQ(im->width, total_width());
  cv::Mat out(im->height, im->width, CV_8U);
  for (int r = 0; r < im->height; ++r) {
    for (int c = 0; c < im->width; ++c) out.at<uint8_t>(r, c) = im->buf[r * im->stride + c];
  }
  image_u8_destroy(im);
  return out;
}

std::vector<std::string> TagFamily::Names() {
  std::vector<std::string> names;
  for (const auto& e : kFamilies) names.emplace_back(e.name);
  return names;
}

}  // namespace rigrecon::synth
