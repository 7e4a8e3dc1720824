// Summary of an lcm-log of a rig (rigrecon-logstat, tools/demo): messages per channel, the last capture
// status of every camera, the last reconstruction status, and per-camera frame counts and sequence gaps.
// Every datagram goes through the validating decode of lib/bus, so a hostile log cannot hurt the reader.
#pragma once

#include <cstdint>
#include <map>
#include <utility>
#include <vector>
#include <optional>
#include <string>

#include "bus/channels.h"
#include "bus/log_reader.h"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"

namespace rigrecon::monitor {

struct CameraStreamStats {
  int64_t frames = 0;          // tag_frame_t messages
  int64_t detections = 0;
  int64_t seq_gaps = 0;        // frames missing by seq (seq restarts are not gaps)
  int64_t seq_restarts = 0;
  int64_t first_utime = 0, last_utime = 0;
};

struct LogSummary {
  int64_t events = 0;
  int64_t rejected = 0;
  std::map<std::string, int64_t> messages_per_channel;
  std::map<std::string, CameraStreamStats> cameras;          // by camera id (from TAGS_ channels)
  std::map<std::string, capture_status_t> last_capture_status;
  std::optional<reconstruct_status_t> last_reconstruct_status;
  int64_t planar_messages = 0, planar_ok = 0, refplane_messages = 0, refplane_ok = 0;
  // The newest reference-plane solve (JSON "last_refplane": status, frame, units, points, views' centres and
  // T_camera_world; tools/demo scores it against the truth).
  std::optional<refplane_t> last_refplane;
  // Every reconstruct_status_t: (utime µs, state), and every planar_motion_t: (utime µs, status name, the
  // cameras the window had no points of, from its message), in log order (fault timelines, e.g. the demo's
  // --kill-test).
  std::vector<std::pair<int64_t, std::string>> status_timeline;
  struct PlanarEntry {
    int64_t utime = 0;
    std::string status_name;
    std::string missing_cameras;  // comma-separated, empty when every camera took part
  };
  std::vector<PlanarEntry> planar_timeline;
  bus::LogReadStats log;  // damage the reader skipped over (log.Lost(): events were lost)
};

// Throws InputError if the log cannot be opened. A damaged log is read past its damage (s.log says how much).
LogSummary SummarizeLog(const std::string& path, const bus::ChannelNames& names);
std::string LogSummaryToJson(const LogSummary& s);

}  // namespace rigrecon::monitor
