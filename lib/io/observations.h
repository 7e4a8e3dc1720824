// Observations JSON (`rigrecon.observations/1`, docs/formats.md): the image points of a rig, per camera and
// per image. Input of the batch solvers, output of the renderer and the scene generators.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace rigrecon::io {

struct CameraInfo {
  std::string id;
  int width = 0;   // px
  int height = 0;  // px
  std::optional<Eigen::Vector4d> K;  // fx, fy, cx, cy (px)
  // Lens distortion applied to normalised coordinates before K (camera/distortion.h); model kNone = the JSON
  // has no "distortion" (docs/formats.md). Only with K.
  camera::Distortion distortion;

  // The camera model when K is known (image size, K, distortion), otherwise nullopt.
  std::optional<camera::CameraModel> Model() const;
};

// One image of one camera: point id -> pixel (u, v).
struct ObservationFrame {
  int64_t utime = 0;  // µs
  std::string camera;
  std::map<std::string, Eigen::Vector2d> points;
};

struct Observations {
  std::vector<CameraInfo> cameras;
  std::vector<ObservationFrame> frames;

  const CameraInfo* FindCamera(const std::string& id) const;
};

// Throws rigrecon::InputError with the file name and what is wrong (bad JSON, wrong format tag, unknown
// camera in a frame, non-finite coordinates, ...).
Observations ReadObservations(const std::string& path);
Observations ParseObservations(const std::string& json_text, const std::string& what = "observations");
void WriteObservations(const Observations& obs, const std::string& path);
std::string ObservationsToJson(const Observations& obs);

}  // namespace rigrecon::io
