#include "capture/image_decode.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <iterator>

#include <apriltag/common/image_u8.h>
#include <apriltag/common/pjpeg.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"

namespace rigrecon::capture {
namespace {

bool LooksLikeJpeg(const std::vector<uint8_t>& bytes) {
  return bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
}

// libapriltag's decoder. Returns false when pjpeg cannot decode (the caller may fall back to OpenCV).
bool DecodeWithPjpeg(const uint8_t* data, std::size_t size, uint32_t flags, cv::Mat* gray) {
  int err = 0;
  pjpeg_t* pj = pjpeg_create_from_buffer(const_cast<uint8_t*>(data), static_cast<int>(size), flags, &err);
  if (pj == nullptr) return false;
  bool ok = false;
  if (err == 0 && pj->error == 0 && pj->width > 0 && pj->height > 0) {
    image_u8_t* im = pjpeg_to_u8_baseline(pj);
    if (im != nullptr) {
      cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<std::size_t>(im->stride));
      view.copyTo(*gray);
      image_u8_destroy(im);
      ok = true;
    }
  }
  pjpeg_destroy(pj);
  return ok;
}

bool DecodeWithOpenCv(const uint8_t* data, std::size_t size, cv::Mat* gray) {
  try {
    const cv::Mat raw(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data));
    cv::Mat decoded = cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
    if (decoded.empty()) return false;
    *gray = decoded;
    return true;
  } catch (const cv::Exception&) {
    return false;
  }
}

}  // namespace

bool DecodeImageBuffer(const std::vector<uint8_t>& bytes, const std::string& name, cv::Mat* gray,
                       std::string* error) {
  if (bytes.empty()) {
    *error = name + ": empty file";
    return false;
  }
  if (LooksLikeJpeg(bytes)) {
    if (DecodeWithPjpeg(bytes.data(), bytes.size(), 0, gray)) return true;
  }
  if (DecodeWithOpenCv(bytes.data(), bytes.size(), gray)) return true;
  *error = name + ": cannot decode image (corrupt or unsupported format)";
  return false;
}

bool DecodeImageFile(const std::string& path, cv::Mat* gray, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    *error = path + ": read error";
    return false;
  }
  return DecodeImageBuffer(bytes, path, gray, error);
}

PixelFormat ParsePixelFormat(const std::string& name) {
  std::string upper(name);
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return std::toupper(c); });
  if (upper == "GREY" || upper == "GRAY") return PixelFormat::kGrey;
  if (upper == "YUYV") return PixelFormat::kYuyv;
  if (upper == "MJPG" || upper == "MJPEG") return PixelFormat::kMjpeg;
  throw InputError("unsupported pixel format '" + name + "' (GREY, YUYV, MJPG)");
}

uint32_t FourCc(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey: return V4L2_PIX_FMT_GREY;
    case PixelFormat::kYuyv: return V4L2_PIX_FMT_YUYV;
    case PixelFormat::kMjpeg: return V4L2_PIX_FMT_MJPEG;
  }
  return 0;
}

std::string PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey: return "GREY";
    case PixelFormat::kYuyv: return "YUYV";
    case PixelFormat::kMjpeg: return "MJPG";
  }
  return "?";
}

bool ConvertRawFrame(PixelFormat format, const uint8_t* data, std::size_t size, int width, int height,
                     int bytesperline, cv::Mat* gray, std::string* error) {
  if (width <= 0 || height <= 0) {
    *error = "frame with no size";
    return false;
  }
  switch (format) {
    case PixelFormat::kGrey: {
      const std::size_t stride = bytesperline > 0 ? static_cast<std::size_t>(bytesperline) : width;
      if (size < stride * static_cast<std::size_t>(height - 1) + static_cast<std::size_t>(width)) {
        *error = "short GREY frame (" + std::to_string(size) + " bytes)";
        return false;
      }
      cv::Mat(height, width, CV_8UC1, const_cast<uint8_t*>(data), stride).copyTo(*gray);
      return true;
    }
    case PixelFormat::kYuyv: {
      const std::size_t stride = bytesperline > 0 ? static_cast<std::size_t>(bytesperline) : 2u * width;
      if (size < stride * static_cast<std::size_t>(height - 1) + 2u * static_cast<std::size_t>(width)) {
        *error = "short YUYV frame (" + std::to_string(size) + " bytes)";
        return false;
      }
      // Y0 U Y1 V: the luma is every other byte; that is the grey image the detector wants.
      const cv::Mat yuyv(height, width, CV_8UC2, const_cast<uint8_t*>(data), stride);
      gray->create(height, width, CV_8UC1);
      cv::extractChannel(yuyv, *gray, 0);
      return true;
    }
    case PixelFormat::kMjpeg: {
      if (DecodeWithOpenCv(data, size, gray) ||
          DecodeWithPjpeg(data, size, PJPEG_MJPEG, gray)) {  // pjpeg: JPEGs without DHT segments
        if (gray->cols != width || gray->rows != height) {
          *error = "MJPEG frame is " + std::to_string(gray->cols) + "x" + std::to_string(gray->rows) +
                   ", format says " + std::to_string(width) + "x" + std::to_string(height);
          return false;
        }
        return true;
      }
      *error = "corrupt MJPEG frame (" + std::to_string(size) + " bytes)";
      return false;
    }
  }
  *error = "unknown pixel format";
  return false;
}

}  // namespace rigrecon::capture
