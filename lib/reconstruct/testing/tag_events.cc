#include "reconstruct/testing/tag_events.h"

#include <algorithm>
#include <map>
#include <string>

#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::reconstruct::testing {

std::vector<Event> TagFrameEvents(const io::Observations& obs, const config::RigConfig& rig) {
  std::vector<Event> events;
  std::map<std::string, int64_t> seq;
  for (const io::ObservationFrame& f : obs.frames) {
    tag_frame_t m{};
    m.utime = f.utime;
    m.seq = seq[f.camera]++;
    m.camera_id = f.camera;
    const io::CameraInfo* c = obs.FindCamera(f.camera);
    m.width = c ? c->width : 640;
    m.height = c ? c->height : 480;
    m.capture_utime = f.utime + 1000;
    m.source = "test";
    std::map<int, std::map<std::string, Eigen::Vector2d>> tags;
    for (const auto& [id, uv] : f.points) {
      const auto colon = id.find(':');
      tags[std::stoi(id.substr(0, colon))][id.substr(colon + 1)] = uv;
    }
    for (const auto& [tag, pts] : tags) {
      if (!pts.count("0") || !pts.count("1") || !pts.count("2") || !pts.count("3")) continue;
      tag_detection_t d{};
      d.utime = m.utime;
      d.seq = m.seq;
      d.id = tag;
      d.decision_margin = 100;
      Eigen::Vector2d centre = Eigen::Vector2d::Zero();
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d& uv = pts.at(std::to_string(k));
        d.corners[k][0] = uv.x();
        d.corners[k][1] = uv.y();
        centre += uv / 4;
      }
      if (pts.count("c")) centre = pts.at("c");
      d.center[0] = centre.x();
      d.center[1] = centre.y();
      m.detections.push_back(d);
    }
    m.num_detections = static_cast<int32_t>(m.detections.size());
    Event e;
    e.timestamp = f.utime + 5000;
    e.channel = rig.lcm.channel_prefix + "TAGS_" + f.camera + rig.lcm.channel_suffix;
    e.data.resize(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(e.data.data(), 0, static_cast<int>(e.data.size()));
    events.push_back(std::move(e));
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.timestamp < b.timestamp; });
  return events;
}

}  // namespace rigrecon::reconstruct::testing
