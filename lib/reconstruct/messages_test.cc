// messages.h: every field of the three messages from known values; the angle spread unwraps across +-pi.
#include "reconstruct/messages.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "reconstruct/result_json.h"

namespace rigrecon::reconstruct {
namespace {

double Spread(std::vector<double> a) {
  return AngleSpread(Eigen::Map<Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(a.size())));
}

TEST(Messages, AngleSpreadUnwraps) {
  EXPECT_EQ(Spread({}), 0.0);
  EXPECT_EQ(Spread({1.0}), 0.0);
  EXPECT_NEAR(Spread({0.1, 0.3, 0.2}), 0.2, 1e-15);
  EXPECT_NEAR(Spread({3.1, -3.1}), 2 * M_PI - 6.2, 1e-12);  // across +-pi: 0.083, not 6.2
  EXPECT_NEAR(Spread({0, 2, 4, 6}), 6.0, 1e-12);            // more than pi in steps < pi
}

planar::PlanarResult Estimate() {
  planar::PlanarResult e;
  e.status = planar::PlanarMotionStatus::kOk;
  e.message = "m";
  e.ambiguities = {{planar::PlanarAmbiguity::kAxisTranslationPerCamera, ""},
                   {planar::PlanarAmbiguity::kPointHeightsUnobservable, "cam1"}};
  e.solution.utimes = {10, 20};
  e.solution.angle = Eigen::Vector2d(0.0, 0.5);
  e.solution.t = (Eigen::Matrix2d() << 1, 3, 2, 4).finished();
  e.rms_px = 0.7;
  e.rms_closed_form_px = 0.9;
  e.singular_values = {5, 4, 3};
  e.trig_conditioning = 0.2;
  planar::PlanarCameraSolution c;
  c.id = "own";
  e.solution.cameras = {c};
  return e;
}

// The appended fields: model, units, and per camera T_camera_rig (row-major; zeros for an affine camera), all
// through an encode/decode round trip.
TEST(Messages, PlanarMotionPerspectiveFields) {
  planar::PlanarResult e = Estimate();
  e.model = planar::PlanarCameraModel::kPerspective;
  e.units = "m";
  planar::PlanarCameraSolution persp, affine;
  persp.id = "cam0";
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.1, -0.2, 1.5);
  T(0, 1) = 0.25;  // any layout check: row-major
  persp.perspective = planar::PlanarPerspectiveCamera{camera::CameraModel{}, T};
  affine.id = "cam1";
  const planar_motion_t m = PlanarMotionMessage(e, {persp, affine}, {99, 5, 12.5, 3.5});
  std::vector<uint8_t> bytes(static_cast<std::size_t>(m.getEncodedSize()));
  ASSERT_EQ(m.encode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  planar_motion_t d;
  ASSERT_EQ(d.decode(bytes.data(), 0, static_cast<int>(bytes.size())), static_cast<int>(bytes.size()));
  EXPECT_EQ(d.model, "perspective");
  EXPECT_EQ(d.units, "m");
  ASSERT_EQ(d.T_camera_rig.size(), 2u);
  EXPECT_EQ(d.T_camera_rig[0][1], 0.25);
  EXPECT_EQ(d.T_camera_rig[0][3], 0.1);
  EXPECT_EQ(d.T_camera_rig[0][11], 1.5);
  EXPECT_EQ(d.T_camera_rig[0][15], 1.0);
  for (double v : d.T_camera_rig[1]) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(PlanarMotionMessage(Estimate(), {affine}, {99, 5, 12.5, 3.5}).model, "affine");
}

TEST(Messages, PlanarMotion) {
  planar::PlanarCameraSolution rig_cam;
  rig_cam.id = "cam0";
  rig_cam.P(0, 3) = 7;
  rig_cam.rho = 2;
  rig_cam.SetPoint("1:0", Eigen::Vector3d(1, 2, 3));
  const planar_motion_t m = PlanarMotionMessage(Estimate(), {rig_cam}, {99, 5, 12.5, 3.5});
  EXPECT_EQ(m.utime, 99);
  EXPECT_EQ(m.seq, 5);
  EXPECT_EQ(m.status_name, "OK");
  EXPECT_EQ(m.ambiguities, "axis_translation_per_camera,point_heights_unobservable:cam1");
  ASSERT_EQ(m.num_frames, 2);
  EXPECT_EQ(m.frame_utimes[1], 20);
  EXPECT_EQ(m.angle[1], 0.5);
  EXPECT_EQ(m.t[1][1], 4);
  EXPECT_EQ(m.axis[2], 1);
  EXPECT_EQ(m.plane_basis[1][1], 1);
  ASSERT_EQ(m.num_cameras, 1);  // the cameras passed, not the window's own
  EXPECT_EQ(m.cameras[0].camera_id, "cam0");
  EXPECT_EQ(m.cameras[0].seq, 5);
  EXPECT_EQ(m.cameras[0].P[0][3], 7);
  EXPECT_EQ(m.cameras[0].num_points, 1);
  EXPECT_EQ(m.cameras[0].points[0][2], 3);
  EXPECT_EQ(m.rms_px, 0.7);
  EXPECT_EQ(m.rms_closed_form_px, 0.9);
  EXPECT_EQ(m.num_singular_values, 3);
  EXPECT_NEAR(m.angle_spread, 0.5, 1e-15);
  EXPECT_EQ(m.latency_ms, 12.5);
  EXPECT_EQ(m.solve_time_ms, 3.5);
  planar::PlanarResult bad = Estimate();
  bad.solution.t.resize(2, 1);  // inconsistent lengths: no frames published
  EXPECT_EQ(PlanarMotionMessage(bad, {}, {}).num_frames, 0);
}

TEST(Messages, Refplane) {
  refplane::RefPlaneResult r;
  r.status = refplane::Status::kIllConditioned;
  r.points["10:0"] = Eigen::Vector3d(1, 2, 3);
  r.plane_points["10:2"] = Eigen::Vector3d(0, 1, 0);
  refplane::ViewResult v;
  v.camera = "cam0";
  v.utime = 77;
  v.center = Eigen::Vector3d(4, 5, 6);
  v.P = Eigen::Matrix<double, 3, 4>::Identity();
  r.views.push_back(v);
  r.excluded_points = {"10:1"};
  r.singular_value_ratio = 2.5;
  r.timings.total_ms = 9;
  const refplane_t m = RefplaneMessage(r, 123, 4, false);
  EXPECT_EQ(m.utime, 123);
  EXPECT_EQ(m.status, 7);  // refplane::Status::kIllConditioned
  EXPECT_EQ(m.status_name, "ILL_CONDITIONED");
  EXPECT_EQ(m.frame_kind, "projective");
  ASSERT_EQ(m.num_points, 2);  // the plane point too
  EXPECT_EQ(m.point_ids[0], "10:0");
  EXPECT_EQ(m.points[0][1], 2);
  EXPECT_EQ(m.point_ids[1], "10:2");
  EXPECT_EQ(m.points[1][1], 1);
  ASSERT_EQ(m.num_views, 1);
  EXPECT_EQ(m.views[0].seq, 4);
  EXPECT_EQ(m.views[0].center[2], 6);
  EXPECT_EQ(m.views[0].P[2][2], 1);
  EXPECT_EQ(m.num_excluded, 1);
  EXPECT_EQ(m.singular_value_ratio, 2.5);
  EXPECT_EQ(m.solve_time_ms, 9);
  EXPECT_EQ(RefplaneMessage(r, 123, 4, true).solve_time_ms, 0);
  // Appended fields: a projective frame has arbitrary units and all-zero poses.
  EXPECT_EQ(m.units, "arbitrary");
  ASSERT_EQ(m.T_camera_world.size(), 1u);
  for (double x : m.T_camera_world[0]) EXPECT_EQ(x, 0.0);
  EXPECT_EQ(m.linear_status_name, "NUMERICAL_FAILURE");  // RefPlaneResult's default
  EXPECT_EQ(m.refine_outcome, "not_requested");
}

// A metric frame: units from the result, each view's pose T_camera_world (row-major) from P = K R [I | -C].
TEST(Messages, RefplaneMetricPoses) {
  refplane::RefPlaneResult r;
  r.status = refplane::Status::kOk;
  r.linear_status = refplane::Status::kIllConditioned;
  r.refine_outcome = refplane::RefineOutcome::kConverged;
  r.predicted_error = 0.01;
  r.frame_kind = refplane::FrameKind::kMetric;
  r.units = "m";
  Eigen::Matrix3d K;
  K << 500, 0, 320, 0, 480, 240, 0, 0, 1;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  refplane::ViewResult v;
  v.camera = "cam0";
  v.center = Eigen::Vector3d(0.5, -1, 2);
  v.P << K * R, -K * R * v.center;
  r.views.push_back(v);
  const refplane_t m = RefplaneMessage(r, 1, 2, true);
  EXPECT_EQ(m.units, "m");
  EXPECT_EQ(m.linear_status_name, "ILL_CONDITIONED");
  EXPECT_EQ(m.refine_outcome, "converged");
  EXPECT_EQ(m.predicted_error, 0.01);
  ASSERT_EQ(m.T_camera_world.size(), 1u);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(m.T_camera_world[0][4 * i + j], R(i, j), 1e-12);
    EXPECT_NEAR(m.T_camera_world[0][4 * i + 3], -(R * v.center)(i), 1e-12);
  }
  EXPECT_EQ(m.T_camera_world[0][15], 1.0);
}

// The final estimate (result_json.h): OK only when its trajectory reprojection RMS is finite and within the
// merge bound; an absurd one (the table demo with unestimated clocks gave 5569 px) is NUMERICAL_FAILURE.
TEST(Messages, RigEstimateIsOkOnlyWithinTheRmsBound) {
  RigModel rig;
  planar::PlanarCameraSolution c;
  c.id = "cam0";
  c.P << 400, 0, 0, 320, 0, 400, 0, 240;
  c.rho = 400;
  rig.cameras["cam0"] = c;
  rig.windows_merged = 3;
  std::vector<FramePose> poses(2);
  poses[1].utime = 33'333;
  RigEstimateInputs in;
  in.rig = &rig;
  in.trajectory = &poses;
  in.max_rms_px = 5.0;
  for (double rms : {0.4, 5.0}) {
    in.trajectory_rms_px = rms;
    EXPECT_TRUE(RigEstimateResult(in).ok()) << rms;
  }
  for (double rms : {5.01, 5568.9, std::nan("")}) {
    in.trajectory_rms_px = rms;
    const planar::PlanarResult r = RigEstimateResult(in);
    EXPECT_EQ(r.status, planar::PlanarMotionStatus::kNumericalFailure) << rms;
    EXPECT_NE(r.message.find("merge_max_rms_px"), std::string::npos) << r.message;
    EXPECT_EQ(r.solution.cameras.size(), 1u);  // the content stays for inspection
  }
}

TEST(Messages, Status) {
  StatusReport r;
  r.utime = 5;
  r.seq = 2;
  r.state = "running";
  r.camera_ids = {"a", "b"};
  r.frames_accepted = {10, 20};
  r.last_frame_utime = {1, 2};
  r.rejects = {{"unknown_camera", 3}};
  r.sync_too_late = 4;
  r.window_fill = 7;
  r.window_size = 60;
  r.windows = 9;
  r.windows_ok = 6;
  r.last_planar_status = "OK";
  r.latency_ms_p99 = 40;
  const reconstruct_status_t s = StatusMessage(r);
  EXPECT_EQ(s.num_cameras, 2);
  EXPECT_EQ(s.accepted, 30);
  ASSERT_EQ(s.num_reject_reasons, 2);  // no duplicates: no sync_duplicate entry
  EXPECT_EQ(s.reject_reasons[1], "sync_too_late");
  EXPECT_EQ(s.reject_counts[1], 4);
  EXPECT_EQ(s.windows_solved, 6);
  EXPECT_EQ(s.windows_failed, 3);
  EXPECT_EQ(s.window_fill, 7);
  EXPECT_EQ(s.last_planar_status, "OK");
  EXPECT_EQ(s.latency_ms_p99, 40.0f);
  // Clock fields (appended): per camera, defaults for cameras the report has nothing for.
  EXPECT_EQ(s.clock_state, "disabled");
  ASSERT_EQ(s.clock_offset_us.size(), 2u);
  EXPECT_EQ(s.clock_offset_std_us[1], -1.0);
  EXPECT_EQ(s.clock_camera_state[0], "configured");
  r.clock_state = "applied";
  r.clock_offset_us = {0, 33000};
  r.clock_offset_std_us = {0, 120};
  r.clock_camera_state = {"reference", "estimated"};
  r.clock_applied = 1;
  const reconstruct_status_t c = StatusMessage(r);
  EXPECT_EQ(c.clock_state, "applied");
  EXPECT_EQ(c.clock_offset_us[1], 33000);
  EXPECT_EQ(c.clock_offset_std_us[1], 120);
  EXPECT_EQ(c.clock_estimate_std_us[1], -1.0);  // not given: none
  EXPECT_EQ(c.clock_camera_state[1], "estimated");
  EXPECT_EQ(c.clock_applied, 1);
}

}  // namespace
}  // namespace rigrecon::reconstruct
