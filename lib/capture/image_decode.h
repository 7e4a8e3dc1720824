// Image decoding and pixel conversion into the detector's 8-bit grey image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "capture/image_probe.h"

namespace rigrecon::capture {

// Decodes an image file to grey (CV_8UC1). JPEG goes through libapriltag's own decoder (pjpeg, Y channel),
// which is what produced the AprilTag library's expected detections (OpenCV's libjpeg moves corners by up to
// 0.1 px); JPEGs pjpeg cannot read (e.g. progressive) and PNG go through OpenCV; other formats are refused.
// Returns false and sets *error on an unreadable, corrupt or truncated file and on one whose header declares
// more than `limits` (checked before decoding: image_probe.h).
bool DecodeImageFile(const std::string& path, cv::Mat* gray, std::string* error, const ImageLimits& limits = {});
// Same, from bytes in memory; `name` only for messages.
bool DecodeImageBuffer(const std::vector<uint8_t>& bytes, const std::string& name, cv::Mat* gray,
                       std::string* error, const ImageLimits& limits = {});

// V4L2 pixel formats the daemon decodes.
enum class PixelFormat { kGrey, kYuyv, kMjpeg };
// "GREY", "YUYV", "MJPG" (or "MJPEG"); throws InputError otherwise.
PixelFormat ParsePixelFormat(const std::string& name);
uint32_t FourCc(PixelFormat format);
std::string PixelFormatName(PixelFormat format);

// Converts one raw frame (as a driver delivers it) to grey. `bytesperline` 0 = packed. MJPEG frames may lack
// their Huffman tables (common in webcams). Returns false with *error on a short or corrupt frame.
bool ConvertRawFrame(PixelFormat format, const uint8_t* data, std::size_t size, int width, int height,
                     int bytesperline, cv::Mat* gray, std::string* error);

}  // namespace rigrecon::capture
