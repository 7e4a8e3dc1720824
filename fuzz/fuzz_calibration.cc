// libFuzzer harness: the calibration-file readers (lib/camera/calibration_io.h: OpenCV YAML, ROS camera_info,
// Kalibr camchain, and the format detection the rig YAML's `intrinsics:` goes through). The first byte picks
// the reader, the rest is the file. Bad input must be an InputError; a model that reads must be valid, and
// written back in the same format it must read back equal within the format's text precision.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "camera/calibration_io.h"
#include "common/check.h"

namespace {

namespace cam = rigrecon::camera;

std::string TempPath(const char* suffix) {
  return "/tmp/rigrecon_fuzz_calibration_" + std::to_string(::getpid()) + suffix;
}

void WriteFile(const std::string& path, const uint8_t* data, std::size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

bool Close(const cam::CameraModel& a, const cam::CameraModel& b) {
  if (a.image_size != b.image_size || a.distortion.model != b.distortion.model ||
      a.distortion.coeffs.size() != b.distortion.coeffs.size())
    return false;
  auto near = [](double x, double y) { return std::abs(x - y) <= 1e-9 * std::max(1.0, std::abs(x)); };
  for (int i = 0; i < 4; ++i)
    if (!near(a.K[i], b.K[i])) return false;
  for (std::size_t i = 0; i < a.distortion.coeffs.size(); ++i)
    if (!near(a.distortion.coeffs[i], b.distortion.coeffs[i])) return false;
  return true;
}

// What a reader accepted is a valid model, and the same format's writer and reader give it back.
void RoundTrip(const cam::CameraModel& m, uint8_t format) {
  RIGRECON_CHECK(m.Validate().empty()) << "a reader accepted an invalid model: " << m.Validate();
  const std::string back = TempPath(".back.yaml");
  cam::CameraModel again;
  try {
    switch (format % 3) {
      case 0: cam::WriteOpenCvCalibration(m, back); again = cam::ReadOpenCvCalibration(back); break;
      case 1: cam::WriteRosCameraInfo(m, "fuzz", back); again = cam::ReadRosCameraInfo(back).model; break;
      default: cam::WriteKalibrCamchain({{"cam0", m, std::nullopt, ""}}, back);
               again = cam::ReadKalibrCamchain(back).at(0).model; break;
    }
  } catch (const rigrecon::InputError&) {
    std::remove(back.c_str());
    return;  // not expressible in that format (e.g. rational radtan in a camchain): the writer says so
  }
  std::remove(back.c_str());
  RIGRECON_CHECK(Close(m, again)) << "calibration round trip changed the model";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string path = TempPath(".yaml");
  WriteFile(path, data + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: RoundTrip(cam::ReadCameraCalibration(path, (data[0] & 4) ? "cam1" : ""), 0); break;
      case 1: RoundTrip(cam::ReadOpenCvCalibration(path), 0); break;
      case 2: RoundTrip(cam::ReadRosCameraInfo(path).model, 1); break;
      default:
        for (const cam::KalibrCamera& c : cam::ReadKalibrCamchain(path)) RoundTrip(c.model, 2);
        break;
    }
  } catch (const rigrecon::InputError&) {
  }
  std::remove(path.c_str());
  return 0;
}
