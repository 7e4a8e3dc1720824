// Camera calibration files: one reader and one writer per format, all here (docs/formats.md "Calibration
// files"). Every format stores the principal point in OpenCV's pixel convention (centre of the top-left pixel
// at (0, 0)); rigrecon's is libapriltag's (that centre at (0.5, 0.5)), so readers add kFilePixelOffset to
// cx, cy and writers subtract it. fx, fy and distortion coefficients transfer unchanged.
//
// Readers throw rigrecon::InputError "<file>: <field>: <problem>" for unreadable, unknown or inconsistent
// files (main() turns it into exit 2). Writers throw InputError when the file cannot be written or the model
// cannot be expressed in the format (e.g. a rational radtan model in a Kalibr camchain).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace rigrecon::camera {

// rigrecon pixel coordinate minus the calibration files' (OpenCV's, ROS's, Kalibr's) pixel coordinate.
inline constexpr double kFilePixelOffset = 0.5;
// Largest image side a calibration file may declare (io::kMaxImageSide, the observations reader's bound).
inline constexpr int kMaxCalibrationImageSide = 16384;

enum class CalibrationFormat { kOpenCv, kRosCameraInfo, kKalibrCamchain };
const char* CalibrationFormatName(CalibrationFormat format);  // "opencv", "ros", "kalibr"
bool ParseCalibrationFormat(const std::string& name, CalibrationFormat* format);

// OpenCV calibration YAML as cv::FileStorage writes it (`%YAML:1.0` header, `!!opencv-matrix` with rows, cols,
// dt, data): `camera_matrix` (3×3), `distortion_coefficients` (4, 5, 8, or 12/14 whose extra thin-prism / tilt
// terms are zero), optional `distortion_model` (radtan | plumb_bob | rational_polynomial | equidistant |
// fisheye | none; absent: radtan by the coefficient count), `image_width`, `image_height` (optional).
// All-zero coefficients read as no distortion.
CameraModel ReadOpenCvCalibration(const std::string& path);
void WriteOpenCvCalibration(const CameraModel& model, const std::string& path);

// ROS camera_info YAML: either camera_calibration_parsers' file (`image_width`, `image_height`, `camera_name`,
// `camera_matrix`, `distortion_model`, `distortion_coefficients`, `rectification_matrix`, `projection_matrix`,
// each matrix {rows, cols, data}) or a sensor_msgs/CameraInfo message dump (`width`, `height`,
// `distortion_model`, `D`, `K`, `R`, `P`). distortion_model: plumb_bob (5 coefficients, 4 accepted),
// rational_polynomial (8), equidistant (4); empty D = none. The writer writes the parsers' form with
// R = identity and P = [K | 0].
struct RosCameraInfo {
  std::string camera_name;
  CameraModel model;
};
RosCameraInfo ReadRosCameraInfo(const std::string& path);
void WriteRosCameraInfo(const CameraModel& model, const std::string& camera_name, const std::string& path);

// Kalibr camchain YAML: `camN: {camera_model: pinhole, intrinsics: [fu, fv, pu, pv], distortion_model:
// radtan | equidistant | none, distortion_coeffs: [4 values], resolution: [w, h], T_cn_cnm1 (4×4, camN from
// cam(N-1), optional for cam0), rostopic (optional)}`, cameras in order cam0, cam1, ...
struct KalibrCamera {
  std::string name;  // "cam0", ...
  CameraModel model;
  std::optional<Eigen::Matrix4d> T_cn_cnm1;  // maps points in cam(N-1)'s frame to camN's
  std::string rostopic;
};
std::vector<KalibrCamera> ReadKalibrCamchain(const std::string& path);
void WriteKalibrCamchain(const std::vector<KalibrCamera>& cameras, const std::string& path);

// Recognises the format from the keys (a Kalibr camchain has `cam0.camera_model`; a ROS file has `D`/`K` or
// `camera_name`/`projection_matrix` or a ROS distortion_model name; anything else is read as OpenCV).
CalibrationFormat DetectCalibrationFormat(const std::string& path);
// The one camera of a calibration file in any of the three formats. A camchain with several cameras needs
// `kalibr_camera` (its entry name, e.g. "cam1"); with one camera it may be empty.
CameraModel ReadCameraCalibration(const std::string& path, const std::string& kalibr_camera = "");

}  // namespace rigrecon::camera
