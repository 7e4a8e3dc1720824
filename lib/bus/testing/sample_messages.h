// Filled sample messages of every type, shared by the bus tests and the Java/Python interop check.
#pragma once

#include <string>

#include "rigrecon/affine_camera_t.hpp"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/refplane_view_t.hpp"
#include "rigrecon/tag_detection_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::bus::testing {

inline tag_detection_t MakeDetection(int id, double x, double y) {
  tag_detection_t d{};
  d.utime = 1'700'000'000'000'000;
  d.seq = 7;
  d.id = id;
  d.hamming = 0;
  d.decision_margin = 55.5f;
  d.center[0] = x;
  d.center[1] = y;
  for (int k = 0; k < 4; ++k) {
    d.corners[k][0] = x + (k == 1 || k == 2 ? 10 : -10);
    d.corners[k][1] = y + (k >= 2 ? -10 : 10);
  }
  return d;
}

inline tag_frame_t MakeFrame(const std::string& cam = "cam0", int64_t utime = 1'700'000'000'000'000, int n = 3) {
  tag_frame_t f{};
  f.utime = utime;
  f.seq = 7;
  f.camera_id = cam;
  f.width = 640;
  f.height = 480;
  f.capture_utime = utime + 1000;
  f.detect_time_us = 2300;
  f.source = "frame_000007.png";
  for (int i = 0; i < n; ++i) f.detections.push_back(MakeDetection(i, 100 + 50 * i, 200));
  f.num_detections = n;
  return f;
}

inline capture_status_t MakeCaptureStatus() {
  capture_status_t s{};
  s.utime = 5;
  s.seq = 1;
  s.camera_id = "cam1";
  s.backend = "v4l2";
  s.source = "/dev/video0";
  s.state = "reopening";
  s.fps = 29.97f;
  s.frames = 100;
  s.published = 99;
  s.dropped = 1;
  s.errors = 2;
  s.reopens = 1;
  s.detect_ms_p50 = 2.5f;
  s.detect_ms_p90 = 3.5f;
  s.detect_ms_p99 = 4.5f;
  s.latency_ms_p50 = 3;
  s.latency_ms_p99 = 5;
  s.width = 640;
  s.height = 480;
  s.last_error = "ENODEV";
  s.last_error_utime = 4;
  return s;
}

inline affine_camera_t MakeAffineCamera(const std::string& id) {
  affine_camera_t c{};
  c.utime = 9;
  c.seq = 3;
  c.camera_id = id;
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 4; ++k) c.P[r][k] = r * 4 + k + 0.25;
  c.rho = 1.5;
  c.num_points = 2;
  c.point_ids = {"1:0", "1:c"};
  c.points = {{0.1, 0.2, 0.3}, {-1, -2, -3}};
  return c;
}

inline planar_motion_t MakePlanarMotion() {
  planar_motion_t m{};
  m.utime = 10;
  m.seq = 4;
  m.status = 0;
  m.status_name = "OK";
  m.message = "";
  m.ambiguities = "axis_translation_per_camera";
  m.num_frames = 3;
  m.frame_utimes = {1, 2, 3};
  m.angle = {0, 0.5, 1.0};
  m.t = {{0, 0}, {1, 2}, {3, 4}};
  m.axis[2] = 1;
  m.plane_basis[0][0] = 1;
  m.plane_basis[1][1] = 1;
  m.num_cameras = 2;
  m.cameras = {MakeAffineCamera("cam0"), MakeAffineCamera("cam1")};
  m.rms_px = 0.5;
  m.rms_closed_form_px = 0.7;
  m.num_singular_values = 5;
  m.singular_values = {5, 4, 3, 2, 1};
  m.trig_conditioning = 0.01;
  m.angle_spread = 2.0;
  m.solve_time_ms = 1.2;
  m.latency_ms = 20;
  m.model = "perspective";
  m.units = "m";
  m.T_camera_rig.assign(2, std::vector<double>{1, 0, 0, 0.5, 0, 1, 0, -0.25, 0, 0, 1, 2, 0, 0, 0, 1});
  return m;
}

inline refplane_view_t MakeView(const std::string& cam) {
  refplane_view_t v{};
  v.utime = 11;
  v.seq = 5;
  v.camera_id = cam;
  v.center[0] = 1;
  v.center[1] = 2;
  v.center[2] = 3;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 4; ++k) v.P[r][k] = r - k;
  return v;
}

inline refplane_t MakeRefPlane() {
  refplane_t r{};
  r.utime = 12;
  r.seq = 6;
  r.status = 0;
  r.status_name = "OK";
  r.message = "fine";
  r.frame_kind = "projective";
  r.num_points = 1;
  r.point_ids = {"3:0"};
  r.points = {{1, 2, 3}};
  r.num_views = 2;
  r.views = {MakeView("cam0"), MakeView("cam1")};
  r.singular_value_ratio = 1e13;
  r.rms_px = 0.1;
  r.num_excluded = 1;
  r.excluded_ids = {"9:c"};
  r.solve_time_ms = 3;
  r.units = "m";
  r.T_camera_world.assign(2, std::vector<double>{1, 0, 0, 0.5, 0, 1, 0, -0.25, 0, 0, 1, 2, 0, 0, 0, 1});
  r.linear_status_name = "ILL_CONDITIONED";
  r.refine_outcome = "converged";
  r.predicted_error = 0.02;
  return r;
}

inline reconstruct_status_t MakeReconstructStatus() {
  reconstruct_status_t s{};
  s.utime = 13;
  s.seq = 8;
  s.state = "running";
  s.num_cameras = 2;
  s.camera_ids = {"cam0", "cam1"};
  s.frames_accepted = {10, 11};
  s.last_frame_utime = {100, 101};
  s.accepted = 21;
  s.num_reject_reasons = 1;
  s.reject_reasons = {"out_of_image"};
  s.reject_counts = {3};
  s.window_fill = 40;
  s.window_size = 60;
  s.windows_solved = 5;
  s.windows_failed = 1;
  s.last_planar_status = "OK";
  s.last_refplane_status = "OK";
  s.solve_ms_p50 = 1;
  s.solve_ms_p99 = 2;
  s.latency_ms_p50 = 10;
  s.latency_ms_p99 = 20;
  s.clock_state = "applied";
  s.clock_status = "OK";
  s.clock_offset_us = {0, 1250.5};  // per camera (num_cameras)
  s.clock_offset_std_us = {0, 12.5};
  s.clock_estimate_us = {0, 1251};
  s.clock_estimate_std_us = {0, 12};
  s.clock_camera_state = {"reference", "estimated"};
  s.clock_estimates = 3;
  s.clock_applied = 1;
  return s;
}

}  // namespace rigrecon::bus::testing
