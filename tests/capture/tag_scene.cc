#include "tag_scene.h"

#include <fstream>

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"

namespace rigrecon::capture::testing {

cv::Mat MakeTagScene(int width, int height, std::vector<PlacedTag>* tags, int background) {
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(background));
  apriltag_family_t* family = tag36h11_create();
  for (PlacedTag& t : *tags) {
    image_u8_t* bits = apriltag_to_image(family, static_cast<uint32_t>(t.id));
    RIGRECON_CHECK(bits != nullptr);
    const int s = t.pixels_per_bit;
    for (int r = 0; r < bits->height; ++r) {
      for (int c = 0; c < bits->width; ++c) {
        const uint8_t v = bits->buf[r * bits->stride + c];
        cv::rectangle(image, cv::Rect(t.x + c * s, t.y + r * s, s, s), cv::Scalar(v), cv::FILLED);
      }
    }
    // tag36h11: 10x10 bits, a white ring of one bit, then the black border: its outer edge is 1 bit in.
    const double border = 1.0;
    const double lo_x = t.x + border * s - 0.5, hi_x = t.x + (bits->width - border) * s - 0.5;
    const double lo_y = t.y + border * s - 0.5, hi_y = t.y + (bits->height - border) * s - 0.5;
    t.corners = {{{lo_x, hi_y}, {hi_x, hi_y}, {hi_x, lo_y}, {lo_x, lo_y}}};
    image_u8_destroy(bits);
  }
  tag36h11_destroy(family);
  return image;
}

std::vector<PlacedTag> DefaultTags(int width, int height, int shift) {
  // 20 px per bit at 640x480: large enough that libapriltag's corners are within 0.2 px of the truth (NOTES).
  const int s = std::max(4, std::min(width, height) / 24);
  std::vector<PlacedTag> tags;
  tags.push_back({3, s + shift, s, s, {}});
  tags.push_back({7, width / 2 + shift, s, s, {}});
  tags.push_back({12, width / 4 + shift, height - 10 * s - s / 2, s, {}});
  return tags;
}

void WriteRawFrames(const cv::Mat& gray, const std::string& stem) {
  {
    std::ofstream out(stem + ".grey", std::ios::binary);
    for (int r = 0; r < gray.rows; ++r) out.write(reinterpret_cast<const char*>(gray.ptr(r)), gray.cols);
  }
  {
    std::ofstream out(stem + ".yuyv", std::ios::binary);
    std::vector<uint8_t> row(static_cast<std::size_t>(2 * gray.cols));
    for (int r = 0; r < gray.rows; ++r) {
      for (int c = 0; c < gray.cols; ++c) {
        row[static_cast<std::size_t>(2 * c)] = gray.at<uint8_t>(r, c);
        row[static_cast<std::size_t>(2 * c + 1)] = 128;
      }
      out.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row.size()));
    }
  }
  {
    std::vector<uint8_t> jpg;
    cv::imencode(".jpg", gray, jpg, {cv::IMWRITE_JPEG_QUALITY, 95});
    std::ofstream out(stem + ".mjpg", std::ios::binary);
    out.write(reinterpret_cast<const char*>(jpg.data()), static_cast<std::streamsize>(jpg.size()));
  }
}

}  // namespace rigrecon::capture::testing
