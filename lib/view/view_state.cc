#include "view/view_state.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace rigrecon::view {
namespace {

using Json = nlohmann::json;

double Finite(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

ViewState::ViewState(bus::ChannelNames names, std::vector<std::string> cameras, ViewLimits limits)
    : names_(std::move(names)), limits_(limits) {
  for (auto& id : cameras) CameraFor(id);
}

ViewState::Camera& ViewState::CameraFor(const std::string& id) {
  for (auto& c : cameras_) {
    if (c.id == id) return c;
  }
  cameras_.push_back({});
  cameras_.back().id = id;
  return cameras_.back();
}

void ViewState::Attach(bus::MessageRouter* router) {
  router->Add<tag_frame_t>(names_.TagsPattern(), [this](const tag_frame_t& m, const bus::ReceiveInfo& i) {
    OnTagFrame(m, i.recv_utime);
  });
  router->Add<capture_status_t>(names_.CaptureStatusPattern(),
                                [this](const capture_status_t& m, const bus::ReceiveInfo&) { OnCaptureStatus(m); });
  router->Add<planar_motion_t>(bus::RegexEscape(names_.PlanarMotion()),
                               [this](const planar_motion_t& m, const bus::ReceiveInfo&) { OnPlanar(m); });
  router->Add<refplane_t>(bus::RegexEscape(names_.RefPlane()),
                          [this](const refplane_t& m, const bus::ReceiveInfo&) { OnRefplane(m); });
  router->Add<reconstruct_status_t>(bus::RegexEscape(names_.ReconstructStatus()),
                                    [this](const reconstruct_status_t& m, const bus::ReceiveInfo&) { OnStatus(m); });
}

void ViewState::Attach(bus::Bus* bus) {
  bus->Subscribe<tag_frame_t>(names_.TagsPattern(), [this](const tag_frame_t& m, const bus::ReceiveInfo& i) {
    OnTagFrame(m, i.recv_utime);
  }, {}, 1000);
  bus->Subscribe<capture_status_t>(names_.CaptureStatusPattern(),
                                   [this](const capture_status_t& m, const bus::ReceiveInfo&) { OnCaptureStatus(m); });
  bus->Subscribe<planar_motion_t>(bus::RegexEscape(names_.PlanarMotion()),
                                  [this](const planar_motion_t& m, const bus::ReceiveInfo&) { OnPlanar(m); });
  bus->Subscribe<refplane_t>(bus::RegexEscape(names_.RefPlane()),
                             [this](const refplane_t& m, const bus::ReceiveInfo&) { OnRefplane(m); });
  bus->Subscribe<reconstruct_status_t>(bus::RegexEscape(names_.ReconstructStatus()),
                                       [this](const reconstruct_status_t& m, const bus::ReceiveInfo&) { OnStatus(m); });
}

void ViewState::Message(int64_t utime, const std::string& source, const std::string& text) {
  messages_.push_back({utime, source, text});
  while (messages_.size() > limits_.messages) messages_.pop_front();
}

void ViewState::Note(int64_t utime, const std::string& source, const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  Message(utime, source, text);
  ++version_;
}

void ViewState::OnTagFrame(const tag_frame_t& m, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mu_);
  Camera& c = CameraFor(m.camera_id);
  if (c.last_seq >= 0 && m.seq > c.last_seq + 1) c.seq_gaps += m.seq - c.last_seq - 1;
  c.last_seq = m.seq;
  ++c.tag_frames;
  c.last_detections = m.num_detections;
  c.last_utime = m.utime;
  c.recent_recv.push_back(recv_utime);
  while (c.recent_recv.size() > 64 || (!c.recent_recv.empty() && c.recent_recv.front() < recv_utime - 2'000'000)) {
    c.recent_recv.pop_front();
  }
  newest_utime_ = std::max(newest_utime_, m.utime);
  ++version_;
}

void ViewState::OnCaptureStatus(const capture_status_t& m) {
  std::lock_guard<std::mutex> lock(mu_);
  Camera& c = CameraFor(m.camera_id);
  if (c.have_status && m.seq < c.status_seq) {
    ++c.restarts;
    Message(m.utime, m.camera_id, "capture daemon restarted (status seq " + std::to_string(c.status_seq) + " -> " +
                                      std::to_string(m.seq) + ")");
  }
  if (c.have_status && m.state != c.status.state) Message(m.utime, m.camera_id, "state " + m.state);
  if (!m.last_error.empty() && (!c.have_status || m.last_error_utime != c.status.last_error_utime)) {
    Message(m.last_error_utime != 0 ? m.last_error_utime : m.utime, m.camera_id, m.last_error);
  }
  c.status = m;
  c.status_seq = m.seq;
  c.have_status = true;
  ++version_;
}

void ViewState::OnPlanar(const planar_motion_t& m) {
  std::lock_guard<std::mutex> lock(mu_);
  windows_.push_back({m.seq, m.utime, m.status_name, Finite(m.rms_px), Finite(m.latency_ms), Finite(m.solve_time_ms)});
  while (windows_.size() > limits_.windows) windows_.pop_front();
  if (m.status_name != last_planar_status_) {
    Message(m.utime, "planar", m.status_name + (m.message.empty() ? "" : ": " + m.message));
    last_planar_status_ = m.status_name;
  }
  if (m.status == 0) {
    for (int f = 0; f < m.num_frames; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      trajectory_[m.frame_utimes[fi]] = {Finite(m.t[fi][0]), Finite(m.t[fi][1]), Finite(m.angle[fi])};
    }
    while (trajectory_.size() > limits_.trajectory) trajectory_.erase(trajectory_.begin());
    // Each camera's viewing direction d = r1 x r2 (rows of P[:, 0:3], docs/math.md §A.0) in plane-basis
    // coordinates: the top view draws it where the camera sits (affine cameras are at infinity).
    for (const affine_camera_t& a : m.cameras) {
      const double r1[3] = {a.P[0][0], a.P[0][1], a.P[0][2]}, r2[3] = {a.P[1][0], a.P[1][1], a.P[1][2]};
      const double d[3] = {r1[1] * r2[2] - r1[2] * r2[1], r1[2] * r2[0] - r1[0] * r2[2], r1[0] * r2[1] - r1[1] * r2[0]};
      double x = 0, y = 0;
      for (int i = 0; i < 3; ++i) x += m.plane_basis[i][0] * d[i], y += m.plane_basis[i][1] * d[i];
      const double n = std::hypot(x, y);
      Camera& c = CameraFor(a.camera_id);
      if (n > 1e-12 && std::isfinite(n)) {
        c.direction[0] = x / n;
        c.direction[1] = y / n;
        c.have_direction = true;
      }
      c.rho = Finite(a.rho);
    }
  }
  newest_utime_ = std::max(newest_utime_, m.utime);
  ++version_;
}

void ViewState::OnRefplane(const refplane_t& m) {
  std::lock_guard<std::mutex> lock(mu_);
  if (m.status_name != last_refplane_status_) {
    Message(m.utime, "refplane", m.status_name + (m.message.empty() ? "" : ": " + m.message));
    last_refplane_status_ = m.status_name;
  }
  if (m.status == 0 || !have_refplane_) {
    refplane_ = m;
    have_refplane_ = true;
  }
  ++version_;
}

void ViewState::OnStatus(const reconstruct_status_t& m) {
  std::lock_guard<std::mutex> lock(mu_);
  if (have_service_ && m.seq < service_.seq) Message(m.utime, "service", "reconstruction service restarted");
  if (m.state != last_state_) {
    Message(m.utime, "service", "state " + m.state);
    last_state_ = m.state;
  }
  service_ = m;
  have_service_ = true;
  ++version_;
}

uint64_t ViewState::version() const {
  std::lock_guard<std::mutex> lock(mu_);
  return version_;
}

std::string ViewState::SnapshotJson() const {
  std::lock_guard<std::mutex> lock(mu_);
  Json j;
  j["format"] = "rigrecon.view_state/1";
  j["version"] = version_;
  j["newest_utime"] = newest_utime_;
  Json cams = Json::array();
  for (const Camera& c : cameras_) {
    Json cj = {{"id", c.id}, {"tag_frames", c.tag_frames}, {"seq_gaps", c.seq_gaps}, {"detections", c.last_detections},
               {"restarts", c.restarts}, {"last_utime", c.last_utime}};
    double fps = 0;
    if (c.recent_recv.size() >= 2 && c.recent_recv.back() > c.recent_recv.front()) {
      fps = 1e6 * static_cast<double>(c.recent_recv.size() - 1) /
            static_cast<double>(c.recent_recv.back() - c.recent_recv.front());
    }
    cj["tag_fps"] = fps;
    if (c.have_status) {
      const capture_status_t& s = c.status;
      cj["capture"] = {{"state", s.state},     {"backend", s.backend}, {"source", s.source},
                       {"fps", Finite(s.fps)}, {"frames", s.frames},   {"published", s.published},
                       {"dropped", s.dropped}, {"errors", s.errors},   {"reopens", s.reopens},
                       {"detect_ms_p50", Finite(s.detect_ms_p50)},     {"latency_ms_p99", Finite(s.latency_ms_p99)},
                       {"width", s.width},     {"height", s.height},   {"last_error", s.last_error}};
    }
    if (c.have_direction) cj["direction"] = {c.direction[0], c.direction[1]};
    if (c.rho > 0) cj["rho"] = c.rho;
    cams.push_back(std::move(cj));
  }
  j["cameras"] = std::move(cams);
  if (have_service_) {
    const reconstruct_status_t& s = service_;
    Json rejects = Json::object();
    for (int i = 0; i < s.num_reject_reasons; ++i) rejects[s.reject_reasons[static_cast<std::size_t>(i)]] = s.reject_counts[static_cast<std::size_t>(i)];
    j["service"] = {{"state", s.state},
                    {"seq", s.seq},
                    {"utime", s.utime},
                    {"accepted", s.accepted},
                    {"rejects", rejects},
                    {"window_fill", s.window_fill},
                    {"window_size", s.window_size},
                    {"windows_solved", s.windows_solved},
                    {"windows_failed", s.windows_failed},
                    {"last_planar_status", s.last_planar_status},
                    {"last_refplane_status", s.last_refplane_status},
                    {"solve_ms_p50", Finite(s.solve_ms_p50)},
                    {"solve_ms_p99", Finite(s.solve_ms_p99)},
                    {"latency_ms_p50", Finite(s.latency_ms_p50)},
                    {"latency_ms_p99", Finite(s.latency_ms_p99)}};
  }
  Json traj = Json::array();
  for (const auto& [utime, p] : trajectory_) traj.push_back({utime, p[0], p[1], p[2]});
  j["trajectory"] = std::move(traj);
  Json win = Json::array();
  for (const Window& w : windows_) {
    win.push_back({{"seq", w.seq}, {"utime", w.utime}, {"status", w.status}, {"rms_px", w.rms_px},
                   {"latency_ms", w.latency_ms}, {"solve_ms", w.solve_ms}});
  }
  j["windows"] = std::move(win);
  if (have_refplane_) {
    const refplane_t& r = refplane_;
    Json pts = Json::array(), views = Json::array();
    for (const auto& p : r.points) pts.push_back({Finite(p[0]), Finite(p[1]), Finite(p[2])});
    for (const auto& v : r.views) {
      views.push_back({{"camera", v.camera_id}, {"center", {Finite(v.center[0]), Finite(v.center[1]), Finite(v.center[2])}}});
    }
    j["refplane"] = {{"status", r.status_name}, {"frame_kind", r.frame_kind}, {"rms_px", Finite(r.rms_px)},
                     {"seq", r.seq}, {"points", pts}, {"views", views}};
  }
  Json msgs = Json::array();
  for (const Msg& m : messages_) msgs.push_back({{"utime", m.utime}, {"source", m.source}, {"text", m.text}});
  j["messages"] = std::move(msgs);
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // bus strings need not be UTF-8
}

}  // namespace rigrecon::view
