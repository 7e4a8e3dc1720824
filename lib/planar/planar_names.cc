// The names of the planar solver's statuses and ambiguities (planar_solver.h) and their parsing, in a file of
// their own: the result reader (planar_result_io.cc) needs them without the solver (its fuzz harness links
// only these).
#include <optional>
#include <string>
#include <vector>

#include "planar/planar_pipeline.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

const char* StatusName(PlanarMotionStatus status) {
  switch (status) {
    case PlanarMotionStatus::kOk: return "OK";
    case PlanarMotionStatus::kInvalidInput: return "INVALID_INPUT";
    case PlanarMotionStatus::kTooFewPoints: return "TOO_FEW_POINTS";
    case PlanarMotionStatus::kTooFewFrames: return "TOO_FEW_FRAMES";
    case PlanarMotionStatus::kNoRotation: return "NO_ROTATION";
    case PlanarMotionStatus::kRotationWithoutFreeTranslation: return "ROTATION_WITHOUT_FREE_TRANSLATION";
    case PlanarMotionStatus::kStraightLineTranslation: return "STRAIGHT_LINE_TRANSLATION";
    case PlanarMotionStatus::kTrigIllConditioned: return "TRIG_ILL_CONDITIONED";
    case PlanarMotionStatus::kAllCamerasInMotionPlane: return "ALL_CAMERAS_IN_MOTION_PLANE";
    case PlanarMotionStatus::kNumericalFailure: return "NUMERICAL_FAILURE";
    case PlanarMotionStatus::kNoObservations: return "NO_OBSERVATIONS";
    case PlanarMotionStatus::kNoWindow: return "NO_WINDOW";
  }
  return "UNKNOWN";
}

const char* AmbiguityName(PlanarAmbiguity ambiguity) {
  switch (ambiguity) {
    case PlanarAmbiguity::kAxisTranslationPerCamera: return "axis_translation_per_camera";
    case PlanarAmbiguity::kAxisSignPerCamera: return "axis_sign_per_camera";
    case PlanarAmbiguity::kPointHeightsUnobservable: return "point_heights_unobservable";
  }
  return "unknown";
}

std::optional<PlanarMotionStatus> StatusFromName(const std::string& name) {
  for (int i = static_cast<int>(PlanarMotionStatus::kOk); i <= static_cast<int>(PlanarMotionStatus::kNoWindow); ++i)
    if (name == StatusName(static_cast<PlanarMotionStatus>(i))) return static_cast<PlanarMotionStatus>(i);
  return std::nullopt;
}

std::optional<PlanarAmbiguityEntry> AmbiguityFromString(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  for (PlanarAmbiguity a : {PlanarAmbiguity::kAxisTranslationPerCamera, PlanarAmbiguity::kAxisSignPerCamera,
                            PlanarAmbiguity::kPointHeightsUnobservable})
    if (kind == AmbiguityName(a)) return PlanarAmbiguityEntry{a, colon == std::string::npos ? "" : text.substr(colon + 1)};
  return std::nullopt;
}

std::vector<std::string> PlanarResult::AmbiguityStrings() const {
  std::vector<std::string> out;
  for (const auto& a : ambiguities)
    out.push_back(std::string(AmbiguityName(a.kind)) + (a.camera_id.empty() ? "" : ":" + a.camera_id));
  return out;
}

const char* CameraModelName(PlanarCameraModel model) {
  switch (model) {
    case PlanarCameraModel::kAffine: return "affine";
    case PlanarCameraModel::kPerspective: return "perspective";
  }
  return "unknown";
}

std::optional<PlanarCameraModel> CameraModelFromName(const std::string& name) {
  for (PlanarCameraModel m : {PlanarCameraModel::kAffine, PlanarCameraModel::kPerspective})
    if (name == CameraModelName(m)) return m;
  return std::nullopt;
}

}  // namespace rigrecon::planar
