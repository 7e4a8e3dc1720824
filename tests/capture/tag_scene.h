// Test images with AprilTags at known places: libapriltag's own bit pattern (apriltag_to_image), scaled by an
// integer number of pixels per bit and pasted axis-aligned, so the true corners are known exactly: the outer
// corners of the black border, at pixel-edge positions (centre of the top-left pixel = (0, 0), so an edge
// between pixels k-1 and k lies at k - 0.5).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace rigrecon::capture::testing {

struct PlacedTag {
  int id = 0;
  int x = 0, y = 0;           // px: top-left of the tag image (including its white quiet ring)
  int pixels_per_bit = 8;
  // Expected corners in libapriltag's order: p[0] bottom-left, p[1] bottom-right, p[2] top-right, p[3] top-left.
  std::array<std::array<double, 2>, 4> corners{};
};

// Grey image of `width` x `height`, background `background`, with tag36h11 tags placed on it (fills corners).
cv::Mat MakeTagScene(int width, int height, std::vector<PlacedTag>* tags, int background = 128);

// A few tags spread over the image, shifted by `shift` px to the right (for moving sequences).
std::vector<PlacedTag> DefaultTags(int width, int height, int shift = 0);

// Writes a frame as raw GREY, raw YUYV (U = V = 128) and MJPEG (quality 95) files <stem>.grey/.yuyv/.mjpg.
void WriteRawFrames(const cv::Mat& gray, const std::string& stem);

}  // namespace rigrecon::capture::testing
