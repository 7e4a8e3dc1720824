#include "bus/channels.h"

namespace rigrecon::bus {

std::string RegexEscape(const std::string& literal) {
  std::string out;
  for (char c : literal) {
    if (std::string("\\^$.|?*+()[]{}").find(c) != std::string::npos) out.push_back('\\');
    out.push_back(c);
  }
  return out;
}

std::string ChannelNames::TagsPattern() const { return RegexEscape(prefix + "TAGS_") + "[A-Za-z0-9_.-]+" + RegexEscape(suffix); }

std::string ChannelNames::CaptureStatusPattern() const {
  return RegexEscape(prefix + "CAPTURE_STATUS_") + "[A-Za-z0-9_.-]+" + RegexEscape(suffix);
}

std::optional<std::string> ChannelNames::CameraOfTagsChannel(const std::string& channel) const {
  const std::string head = prefix + "TAGS_";
  if (channel.size() <= head.size() + suffix.size()) return std::nullopt;
  if (channel.compare(0, head.size(), head) != 0) return std::nullopt;
  if (channel.compare(channel.size() - suffix.size(), suffix.size(), suffix) != 0) return std::nullopt;
  return channel.substr(head.size(), channel.size() - head.size() - suffix.size());
}

}  // namespace rigrecon::bus
