// What rigrecon-view shows (docs/formats.md "rigrecon.view_state/1"): the rig's messages folded into one state
// that a web page draws: per-camera capture status (fps, detections, drops, restarts), the service state, the
// planar solution's cameras in the motion plane and the trajectory, per-window RMS / latency, the reference-plane
// cameras and points, and the last status messages. Fed through bus::MessageRouter (live bus or a log), read
// as JSON by the web server's threads (thread-safe).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "bus/channels.h"
#include "bus/router.h"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::view {

struct ViewLimits {
  std::size_t trajectory = 3000;  // newest trajectory samples kept (one per frame utime)
  std::size_t windows = 300;      // newest planar windows kept for the RMS / latency plot
  std::size_t messages = 40;      // newest status messages kept
};

class ViewState {
 public:
  // `cameras`: the rig's camera ids, shown even before they report (may be empty: cameras appear as they do).
  ViewState(bus::ChannelNames names, std::vector<std::string> cameras, ViewLimits limits = {});

  // Subscribes every rig channel (tags, capture status, results) on the router / the bus.
  void Attach(bus::MessageRouter* router);
  void Attach(bus::Bus* bus);

  void OnTagFrame(const tag_frame_t& m, int64_t recv_utime);
  void OnCaptureStatus(const capture_status_t& m);
  void OnPlanar(const planar_motion_t& m);
  void OnRefplane(const refplane_t& m);
  void OnStatus(const reconstruct_status_t& m);
  // A note of the bridge itself (e.g. "replay started over"), shown with the status messages.
  void Note(int64_t utime, const std::string& source, const std::string& text);

  std::string SnapshotJson() const;  // rigrecon.view_state/1
  uint64_t version() const;          // bumped on every change

 private:
  struct Camera {
    std::string id;
    capture_status_t status{};
    bool have_status = false;
    int64_t status_seq = -1;
    int64_t restarts = 0;
    int64_t tag_frames = 0, last_seq = -1, seq_gaps = 0, last_detections = 0, last_utime = 0;
    std::deque<int64_t> recent_recv;  // µs, receive times of the last tag frames (fps)
    bool have_direction = false;
    double direction[2] = {0, 0};     // viewing direction in the motion plane (plane-basis coordinates)
    double rho = 0;
  };
  Camera& CameraFor(const std::string& id);
  void Message(int64_t utime, const std::string& source, const std::string& text);

  bus::ChannelNames names_;
  ViewLimits limits_;
  mutable std::mutex mu_;
  uint64_t version_ = 0;
  std::vector<Camera> cameras_;
  reconstruct_status_t service_{};
  bool have_service_ = false;
  std::string last_state_;
  std::map<int64_t, std::array<double, 3>> trajectory_;  // utime -> (x, y, angle) in plane-basis coordinates
  struct Window {
    int64_t seq, utime;
    std::string status;
    double rms_px, latency_ms, solve_ms;
  };
  std::deque<Window> windows_;
  std::string last_planar_status_, last_refplane_status_;
  refplane_t refplane_{};
  bool have_refplane_ = false;
  struct Msg {
    int64_t utime;
    std::string source, text;
  };
  std::deque<Msg> messages_;
  int64_t newest_utime_ = 0;
};

}  // namespace rigrecon::view
