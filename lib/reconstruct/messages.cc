#include "reconstruct/messages.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "refplane/refplane_metric_frame.h"

namespace rigrecon::reconstruct {

double AngleSpread(const Eigen::VectorXd& angles) {
  if (angles.size() == 0) return 0;
  double a = angles[0], lo = a, hi = a;
  for (Eigen::Index f = 1; f < angles.size(); ++f) {
    a += std::remainder(angles[f] - angles[f - 1], 2 * M_PI);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  return hi - lo;
}

planar_motion_t PlanarMotionMessage(const planar::PlanarResult& e,
                                    const std::vector<planar::PlanarCameraSolution>& cameras,
                                    const PlanarMessageInfo& info) {
  const planar::PlanarMotionSolution& s = e.solution;
  planar_motion_t m{};
  m.utime = info.utime;
  m.seq = info.seq;
  m.status = static_cast<int32_t>(e.status);
  m.status_name = planar::StatusName(e.status);
  m.message = e.message;
  for (const auto& a : e.AmbiguityStrings()) m.ambiguities += (m.ambiguities.empty() ? "" : ",") + a;
  const auto F = static_cast<Eigen::Index>(s.utimes.size());
  if (s.angle.size() == F && s.t.cols() == F) {
    for (Eigen::Index f = 0; f < F; ++f) {
      m.frame_utimes.push_back(s.utimes[static_cast<std::size_t>(f)]);
      m.angle.push_back(s.angle[f]);
      m.t.push_back({s.t(0, f), s.t(1, f)});
    }
  }
  m.num_frames = static_cast<int32_t>(m.frame_utimes.size());
  for (int i = 0; i < 3; ++i) {
    m.axis[i] = s.axis(i);
    for (int j = 0; j < 2; ++j) m.plane_basis[i][j] = s.plane_basis(i, j);
  }
  for (const planar::PlanarCameraSolution& c : cameras) {
    affine_camera_t a{};
    a.utime = m.utime;
    a.seq = m.seq;
    a.camera_id = c.id;
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 4; ++j) a.P[i][j] = c.P(i, j);
    }
    a.rho = c.rho;
    for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
      const Eigen::Vector3d p = c.points.col(static_cast<Eigen::Index>(n));
      a.point_ids.push_back(c.point_ids[n]);
      a.points.push_back({p.x(), p.y(), p.z()});
    }
    a.num_points = static_cast<int32_t>(a.point_ids.size());
    m.cameras.push_back(std::move(a));
    std::vector<double> T(16, 0.0);  // zeros: affine camera
    if (c.perspective)
      for (int i = 0; i < 16; ++i) T[static_cast<std::size_t>(i)] = c.perspective->T_camera_rig(i / 4, i % 4);
    m.T_camera_rig.push_back(T);
  }
  m.model = planar::CameraModelName(e.model);
  m.units = e.units;
  m.num_cameras = static_cast<int32_t>(m.cameras.size());
  m.rms_px = e.rms_px;
  m.rms_closed_form_px = e.rms_closed_form_px;
  m.singular_values = e.singular_values;
  m.num_singular_values = static_cast<int32_t>(m.singular_values.size());
  m.trig_conditioning = e.trig_conditioning;
  m.angle_spread = AngleSpread(s.angle);
  m.solve_time_ms = info.solve_ms;
  m.latency_ms = info.latency_ms;
  return m;
}

refplane_t RefplaneMessage(const refplane::RefPlaneResult& r, int64_t utime, int64_t seq, bool zero_times) {
  refplane_t msg{};
  msg.utime = utime;
  msg.seq = seq;
  msg.status = static_cast<int32_t>(r.status);  // refplane_t.lcm: refplane::Status as integer
  msg.status_name = r.status_name();
  msg.message = r.message;
  msg.frame_kind = refplane::FrameKindName(r.frame_kind);
  // Off-plane points, then the plane points (x, y, w) as their finite representative (an id in both: the
  // off-plane one).
  std::map<std::string, Eigen::Vector3d> points = r.points;
  for (const auto& [id, x] : r.plane_points) points.emplace(id, x);
  for (const auto& [id, x] : points) {
    msg.point_ids.push_back(id);
    msg.points.push_back({x.x(), x.y(), x.z()});
  }
  msg.num_points = static_cast<int32_t>(msg.point_ids.size());
  for (const refplane::ViewResult& v : r.views) {
    refplane_view_t rv{};
    rv.utime = v.utime;
    rv.seq = msg.seq;
    rv.camera_id = v.camera;
    for (int i = 0; i < 3; ++i) rv.center[i] = v.center(i);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) rv.P[i][j] = v.P(i, j);
    }
    msg.views.push_back(rv);
  }
  msg.num_views = static_cast<int32_t>(msg.views.size());
  msg.singular_value_ratio = r.singular_value_ratio;
  msg.rms_px = r.rms_px;
  msg.excluded_ids = r.excluded_points;
  msg.num_excluded = static_cast<int32_t>(msg.excluded_ids.size());
  msg.solve_time_ms = zero_times ? 0.0 : r.timings.total_ms;
  // Appended fields (refplane_t.lcm): the metric frame's units and camera poses, the status before refinement.
  msg.units = r.frame_kind == refplane::FrameKind::kMetric && !r.units.empty() ? r.units : "arbitrary";
  for (const refplane::ViewResult& v : r.views) {
    std::vector<double> T(16, 0.0);  // zeros: projective frame
    if (const std::optional<Eigen::Matrix4d> pose = refplane::CameraPose(r, v))
      for (int i = 0; i < 16; ++i) T[static_cast<std::size_t>(i)] = (*pose)(i / 4, i % 4);
    msg.T_camera_world.push_back(std::move(T));
  }
  msg.linear_status_name = refplane::StatusName(r.linear_status);
  msg.refine_outcome = refplane::RefineOutcomeName(r.refine_outcome);
  msg.predicted_error = r.predicted_error;
  return msg;
}

reconstruct_status_t StatusMessage(const StatusReport& r) {
  reconstruct_status_t s{};
  s.utime = r.utime;
  s.seq = r.seq;
  s.state = r.state;
  s.camera_ids = r.camera_ids;
  s.num_cameras = static_cast<int32_t>(r.camera_ids.size());
  s.frames_accepted = r.frames_accepted;
  s.last_frame_utime = r.last_frame_utime;
  s.accepted = 0;
  for (int64_t a : r.frames_accepted) s.accepted += a;
  for (const auto& [name, count] : r.rejects) {
    s.reject_reasons.push_back(name);
    s.reject_counts.push_back(count);
  }
  if (r.sync_too_late > 0) {
    s.reject_reasons.push_back("sync_too_late");
    s.reject_counts.push_back(r.sync_too_late);
  }
  if (r.sync_duplicates > 0) {
    s.reject_reasons.push_back("sync_duplicate");
    s.reject_counts.push_back(r.sync_duplicates);
  }
  s.num_reject_reasons = static_cast<int32_t>(s.reject_reasons.size());
  s.window_fill = r.window_fill;
  s.window_size = r.window_size;
  s.windows_solved = r.windows_ok;
  s.windows_failed = r.windows - r.windows_ok;
  s.last_planar_status = r.last_planar_status;
  s.last_refplane_status = r.last_refplane_status;
  s.solve_ms_p50 = static_cast<float>(r.solve_ms_p50);
  s.solve_ms_p99 = static_cast<float>(r.solve_ms_p99);
  s.latency_ms_p50 = static_cast<float>(r.latency_ms_p50);
  s.latency_ms_p99 = static_cast<float>(r.latency_ms_p99);
  const std::size_t n = r.camera_ids.size();
  auto per_camera = [n](std::vector<double> v, double missing) {
    v.resize(n, missing);
    return v;
  };
  s.clock_state = r.clock_state;
  s.clock_status = r.clock_status;
  s.clock_message = r.clock_message;
  s.clock_offset_us = per_camera(r.clock_offset_us, 0.0);
  s.clock_offset_std_us = per_camera(r.clock_offset_std_us, -1.0);
  s.clock_estimate_us = per_camera(r.clock_estimate_us, 0.0);
  s.clock_estimate_std_us = per_camera(r.clock_estimate_std_us, -1.0);
  s.clock_camera_state = r.clock_camera_state;
  s.clock_camera_state.resize(n, "configured");
  s.clock_estimates = r.clock_estimates;
  s.clock_applied = r.clock_applied;
  s.clock_jumps = r.clock_jumps;
  s.clock_estimate_ms_p50 = static_cast<float>(r.clock_estimate_ms_p50);
  s.clock_estimate_ms_p99 = static_cast<float>(r.clock_estimate_ms_p99);
  return s;
}

}  // namespace rigrecon::reconstruct
