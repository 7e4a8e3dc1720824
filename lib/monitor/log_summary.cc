#include "monitor/log_summary.h"
#include "io/json_util.h"

#include <nlohmann/json.hpp>

#include "bus/log_reader.h"
#include "bus/router.h"
#include "common/check.h"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::monitor {

LogSummary SummarizeLog(const std::string& path, const bus::ChannelNames& names) {
  bus::LogReader log(path);  // throws InputError; bounded, resynchronises over damage
  LogSummary s;
  bus::MessageRouter router;
  std::map<std::string, int64_t> last_seq;
  router.Add<tag_frame_t>(names.TagsPattern(), [&](const tag_frame_t& f, const bus::ReceiveInfo&) {
    CameraStreamStats& c = s.cameras[f.camera_id];
    auto it = last_seq.find(f.camera_id);
    if (it != last_seq.end()) {
      if (f.seq <= it->second) ++c.seq_restarts;
      else c.seq_gaps += f.seq - it->second - 1;
    }
    last_seq[f.camera_id] = f.seq;
    if (c.frames == 0) c.first_utime = f.utime;
    c.last_utime = f.utime;
    ++c.frames;
    c.detections += f.num_detections;
  });
  router.Add<capture_status_t>(names.CaptureStatusPattern(),
                               [&](const capture_status_t& m, const bus::ReceiveInfo&) { s.last_capture_status[m.camera_id] = m; });
  router.Add<reconstruct_status_t>(bus::RegexEscape(names.ReconstructStatus()),
                                   [&](const reconstruct_status_t& m, const bus::ReceiveInfo&) {
                                     s.last_reconstruct_status = m;
                                     s.status_timeline.emplace_back(m.utime, m.state);
                                   });
  router.Add<planar_motion_t>(bus::RegexEscape(names.PlanarMotion()), [&](const planar_motion_t& m, const bus::ReceiveInfo&) {
    ++s.planar_messages;
    if (m.status == 0) ++s.planar_ok;
    // Reconstructor's note: "cameras without points in every keyframe: cam0,cam1" (up to the next "; ").
    LogSummary::PlanarEntry e{m.utime, m.status_name, ""};
    const std::string key = "cameras without points in every keyframe: ";
    const auto at = m.message.find(key);
    if (at != std::string::npos) {
      const auto from = at + key.size();
      e.missing_cameras = m.message.substr(from, m.message.find("; ", from) - from);
    }
    s.planar_timeline.push_back(std::move(e));
  });
  router.Add<refplane_t>(bus::RegexEscape(names.RefPlane()), [&](const refplane_t& m, const bus::ReceiveInfo&) {
    ++s.refplane_messages;
    if (m.status == 0) ++s.refplane_ok;
    s.last_refplane = m;
  });
  bus::LogEvent ev;
  while (log.Next(&ev)) {
    ++s.events;
    ++s.messages_per_channel[ev.channel];
    router.Dispatch(ev.data.data(), ev.data.size(), {ev.channel, ev.timestamp, ev.data.size()});
  }
  s.rejected = router.counters().TotalRejected();
  s.log = log.stats();
  return s;
}

std::string LogSummaryToJson(const LogSummary& s) {
  nlohmann::json j;
  j["format"] = "rigrecon.log_summary/1";
  j["events"] = s.events;
  j["rejected"] = s.rejected;
  j["messages_per_channel"] = s.messages_per_channel;
  for (const auto& [id, c] : s.cameras) {
    j["cameras"][id] = {{"frames", c.frames}, {"detections", c.detections}, {"seq_gaps", c.seq_gaps},
                        {"seq_restarts", c.seq_restarts}, {"first_utime", c.first_utime}, {"last_utime", c.last_utime}};
  }
  for (const auto& [id, m] : s.last_capture_status) {
    j["capture_status"][id] = {{"state", m.state}, {"frames", m.frames}, {"published", m.published},
                               {"dropped", m.dropped}, {"errors", m.errors}, {"fps", m.fps},
                               {"detect_ms_p50", m.detect_ms_p50}, {"detect_ms_p99", m.detect_ms_p99},
                               {"latency_ms_p50", m.latency_ms_p50}, {"latency_ms_p99", m.latency_ms_p99},
                               {"last_error", m.last_error}};
  }
  if (s.last_reconstruct_status) {
    const auto& r = *s.last_reconstruct_status;
    nlohmann::json rejects = nlohmann::json::object();
    for (std::size_t i = 0; i < r.reject_reasons.size() && i < r.reject_counts.size(); ++i) rejects[r.reject_reasons[i]] = r.reject_counts[i];
    j["reconstruct_status"] = {{"state", r.state}, {"accepted", r.accepted}, {"rejected", rejects},
                               {"windows_solved", r.windows_solved}, {"windows_failed", r.windows_failed},
                               {"last_planar_status", r.last_planar_status}, {"last_refplane_status", r.last_refplane_status},
                               {"solve_ms_p50", r.solve_ms_p50}, {"solve_ms_p99", r.solve_ms_p99},
                               {"latency_ms_p50", r.latency_ms_p50}, {"latency_ms_p99", r.latency_ms_p99}};
  }
  j["planar_messages"] = s.planar_messages;
  j["status_timeline"] = nlohmann::json::array();
  for (const auto& [utime, state] : s.status_timeline) j["status_timeline"].push_back({utime, state});
  j["planar_timeline"] = nlohmann::json::array();
  for (const auto& e : s.planar_timeline) j["planar_timeline"].push_back({e.utime, e.status_name, e.missing_cameras});
  j["planar_ok"] = s.planar_ok;
  j["refplane_messages"] = s.refplane_messages;
  j["refplane_ok"] = s.refplane_ok;
  if (s.last_refplane) {
    const refplane_t& m = *s.last_refplane;
    nlohmann::json r = {{"utime", m.utime}, {"status", m.status_name}, {"message", m.message},
                        {"frame_kind", m.frame_kind}, {"units", m.units}, {"rms_px", m.rms_px},
                        {"linear_status", m.linear_status_name}, {"refine_outcome", m.refine_outcome},
                        {"predicted_error", m.predicted_error}};
    r["points"] = nlohmann::json::object();
    for (std::size_t i = 0; i < m.point_ids.size() && i < m.points.size(); ++i)
      r["points"][m.point_ids[i]] = {m.points[i][0], m.points[i][1], m.points[i][2]};
    r["views"] = nlohmann::json::array();
    for (std::size_t v = 0; v < m.views.size(); ++v) {
      nlohmann::json jv = {{"camera", m.views[v].camera_id},
                           {"center", {m.views[v].center[0], m.views[v].center[1], m.views[v].center[2]}}};
      if (v < m.T_camera_world.size()) jv["T_camera_world"] = m.T_camera_world[v];  // 16, row-major
      r["views"].push_back(jv);
    }
    j["last_refplane"] = r;
  }
  j["log_damage"] = {{"corrupt_regions", s.log.corrupt_regions}, {"skipped_bytes", s.log.skipped_bytes},
                     {"truncated_tail", s.log.truncated_tail}};
  return io::DumpJson(j, 2) + "\n";
}

}  // namespace rigrecon::monitor
