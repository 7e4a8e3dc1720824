#include "capture/image_decode.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <apriltag/common/image_u8.h>
#include <apriltag/common/pjpeg.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/image_probe.h"
#include "common/check.h"

namespace rigrecon::capture {
namespace {

// libapriltag's decoder; only ever given files ProbeImage() walked (kBaselineJpeg, ok), which it decodes
// without leaving its buffers. Returns false when pjpeg still reports an error; *pjpeg_error is its code.
bool DecodeWithPjpeg(const uint8_t* data, std::size_t size, cv::Mat* gray, int* pjpeg_error) {
  int err = 0;
  pjpeg_t* pj = pjpeg_create_from_buffer(const_cast<uint8_t*>(data), static_cast<int>(size), 0, &err);
  *pjpeg_error = err;
  if (pj == nullptr) return false;
  bool ok = false;
  if (err == 0 && pj->error == 0 && pj->width > 0 && pj->height > 0 && pj->ncomponents > 0) {
    image_u8_t* im = pjpeg_to_u8_baseline(pj);
    if (im != nullptr) {
      cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<std::size_t>(im->stride));
      view.copyTo(*gray);
      image_u8_destroy(im);
      ok = true;
    }
  } else if (err == 0) {
    *pjpeg_error = pj->error;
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
                       std::string* error, const ImageLimits& limits) {
  if (bytes.empty()) {
    *error = name + ": empty file";
    return false;
  }
  // Nothing reaches a decoder before its header size is checked and, for baseline JPEG, the whole stream is
  // walked (image_probe.h): truncated, corrupt and oversized files are dropped frames with a reason.
  const ImageProbe probe = ProbeImage(bytes.data(), bytes.size(), limits);
  if (!probe.ok) {
    *error = name + ": " + probe.error;
    return false;
  }
  if (probe.kind == ImageKind::kBaselineJpeg) {
    int pjpeg_error = 0;
    if (DecodeWithPjpeg(bytes.data(), bytes.size(), gray, &pjpeg_error)) return true;
    *error = name + ": corrupt JPEG (libapriltag pjpeg error " + std::to_string(pjpeg_error) + ")";
    return false;
  }
  // PNG, and JPEG kinds pjpeg does not read (progressive, arithmetic coding, multi-scan): libpng / libjpeg.
  if (DecodeWithOpenCv(bytes.data(), bytes.size(), gray)) {
    if (gray->cols != probe.width || gray->rows != probe.height) {
      *error = name + ": decoded " + std::to_string(gray->cols) + "x" + std::to_string(gray->rows) +
               ", the header says " + std::to_string(probe.width) + "x" + std::to_string(probe.height);
      return false;
    }
    return true;
  }
  *error = name + ": cannot decode image (corrupt or unsupported format)";
  return false;
}

bool DecodeImageFile(const std::string& path, cv::Mat* gray, std::string* error, const ImageLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  // A compressed image is smaller than its pixels: a file larger than the pixel cap is not read.
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (!ec && file_size > static_cast<uintmax_t>(limits.max_pixels) * 4) {
    *error = path + ": file of " + std::to_string(file_size) + " bytes is larger than any image under the cap";
    return false;
  }
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    *error = path + ": read error";
    return false;
  }
  return DecodeImageBuffer(bytes, path, gray, error, limits);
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
      // Y0 U Y1 V: the luma is every other byte; that is the grey image the detector wants. A plain loop
      // (vectorised by the compiler) is several times faster than cv::extractChannel here.
      gray->create(height, width, CV_8UC1);
      for (int r = 0; r < height; ++r) {
        const uint8_t* __restrict src = data + static_cast<std::size_t>(r) * stride;
        uint8_t* __restrict dst = gray->ptr<uint8_t>(r);
        for (int c = 0; c < width; ++c) dst[c] = src[2 * c];
      }
      return true;
    }
    case PixelFormat::kMjpeg: {
      // libjpeg (OpenCV) only: it brings the standard Huffman tables webcams leave out. The header's size is
      // checked first (a frame claiming more than the cap is not decoded).
      const ImageProbe probe = ProbeImage(data, size, ImageLimits{}, /*mjpeg=*/true);
      if (!probe.ok) {
        *error = "MJPEG frame: " + probe.error;
        return false;
      }
      if (DecodeWithOpenCv(data, size, gray)) {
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
