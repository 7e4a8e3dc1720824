// Channel names of a rig (docs/architecture.md §3): <prefix>TAGS_<camera><suffix>, <prefix>CAPTURE_STATUS_<camera><suffix>,
// <prefix>PLANAR_MOTION<suffix>, <prefix>REFPLANE<suffix>, <prefix>RECONSTRUCT_STATUS<suffix>. The prefix and
// suffix let two rigs or two tests share one bus.
#pragma once

#include <optional>
#include <string>

namespace rigrecon::bus {

struct ChannelNames {
  std::string prefix;
  std::string suffix;

  std::string Tags(const std::string& camera_id) const { return prefix + "TAGS_" + camera_id + suffix; }
  std::string CaptureStatus(const std::string& camera_id) const { return prefix + "CAPTURE_STATUS_" + camera_id + suffix; }
  std::string PlanarMotion() const { return prefix + "PLANAR_MOTION" + suffix; }
  std::string RefPlane() const { return prefix + "REFPLANE" + suffix; }
  std::string ReconstructStatus() const { return prefix + "RECONSTRUCT_STATUS" + suffix; }
  // LCM subscription regex (whole-name match) for every camera's tags / capture status.
  std::string TagsPattern() const;
  std::string CaptureStatusPattern() const;
  // The camera id of a tags channel, or nullopt if `channel` is not one of this rig's tags channels.
  std::optional<std::string> CameraOfTagsChannel(const std::string& channel) const;
};

// Escapes regex metacharacters so that a literal string can be part of an LCM channel regex.
std::string RegexEscape(const std::string& literal);

}  // namespace rigrecon::bus
