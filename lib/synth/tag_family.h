// The renderer's view of a libapriltag family (lib/tagfamily owns the one table of families): the family's
// geometry and its bit images (apriltag_to_image: one pixel per bit, the white ring included; pixel-identical
// to the official tag PNGs).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "tagfamily/tag_family.h"

namespace rigrecon::synth {

class TagFamily {
 public:
  // A family of lib/tagfamily's table (tagfamily::Names()). Throws InputError for other names.
  explicit TagFamily(const std::string& name);
  ~TagFamily();
  TagFamily(const TagFamily&) = delete;
  TagFamily& operator=(const TagFamily&) = delete;

  const std::string& name() const { return family_.name(); }
  apriltag_family* get() const { return family_.get(); }
  int total_width() const;      // bits across the whole image (tag36h11: 10)
  int width_at_border() const;  // bits across the detected border square (tag36h11: 8)
  int num_codes() const;
  // total_width x total_width CV_8U, 0 = black, 255 = white, row 0 = top of the printed tag.
  cv::Mat BitImage(int id) const;

 private:
  tagfamily::Family family_;
};

}  // namespace rigrecon::synth
