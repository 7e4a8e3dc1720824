// ViewState folds the rig's messages into what the page draws: camera status and restarts, the cameras'
// viewing directions in the motion plane, the trajectory, per-window RMS / latency, refplane, messages.
#include "view/view_state.h"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace rigrecon::view {
namespace {

using Json = nlohmann::json;

planar_motion_t Window(int64_t seq, int64_t t0) {
  planar_motion_t m{};
  m.utime = t0 + 90'000;
  m.seq = seq;
  m.status = 0;
  m.status_name = "OK";
  m.num_frames = 4;
  for (int f = 0; f < 4; ++f) {
    m.frame_utimes.push_back(t0 + 30'000 * f);
    m.angle.push_back(0.1 * f);
    m.t.push_back({{std::cos(0.1 * (t0 / 30'000 + f)), std::sin(0.1 * (t0 / 30'000 + f))}});
  }
  m.axis[2] = 1;
  m.plane_basis[0][0] = 1;
  m.plane_basis[1][1] = 1;
  // One camera looking along +x of the plane (rows e2, e3 of the rig: d = e2 x e3 = e1), scale 50 px/unit.
  affine_camera_t c{};
  c.camera_id = "cam0";
  c.P[0][1] = 50;
  c.P[1][2] = 50;
  c.rho = 50;
  m.cameras.push_back(c);
  m.num_cameras = 1;
  m.rms_px = 0.8;
  m.latency_ms = 12.5;
  return m;
}

TEST(ViewState, FoldsTheRigsMessages) {
  ViewState s({}, {"cam0", "cam1"});
  const uint64_t v0 = s.version();
  capture_status_t cs{};
  cs.camera_id = "cam0";
  cs.state = "running";
  cs.fps = 30;
  cs.seq = 5;
  s.OnCaptureStatus(cs);
  cs.seq = 0;  // the daemon restarted
  cs.state = "starting";
  s.OnCaptureStatus(cs);
  tag_frame_t tf{};
  tf.camera_id = "cam1";
  tf.num_detections = 3;
  for (int i = 0; i < 5; ++i) {
    tf.seq = i == 4 ? 6 : i;  // frames 4 and 5 missing
    tf.utime = 1000 + i;
    s.OnTagFrame(tf, 1'000'000 + 33'333 * i);
  }
  s.OnPlanar(Window(0, 0));
  s.OnPlanar(Window(1, 60'000));  // overlapping frames: one trajectory sample per utime
  reconstruct_status_t rs{};
  rs.state = "running";
  rs.latency_ms_p99 = 20;
  s.OnStatus(rs);
  refplane_t rp{};
  rp.status_name = "OK";
  rp.frame_kind = "projective";
  rp.points.push_back({{1, 2, 3}});
  rp.num_points = 1;
  refplane_view_t view{};
  view.camera_id = "cam0";
  rp.views.push_back(view);
  rp.num_views = 1;
  s.OnRefplane(rp);
  EXPECT_GT(s.version(), v0);

  const Json j = Json::parse(s.SnapshotJson());
  EXPECT_EQ(j["format"], "rigrecon.view_state/1");
  ASSERT_EQ(j["cameras"].size(), 2u);
  const Json& c0 = j["cameras"][0];
  EXPECT_EQ(c0["id"], "cam0");
  EXPECT_EQ(c0["restarts"], 1);
  EXPECT_EQ(c0["capture"]["state"], "starting");
  EXPECT_NEAR(c0["direction"][0].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(c0["direction"][1].get<double>(), 0.0, 1e-12);
  const Json& c1 = j["cameras"][1];
  EXPECT_EQ(c1["tag_frames"], 5);
  EXPECT_EQ(c1["seq_gaps"], 2);
  EXPECT_EQ(c1["detections"], 3);
  EXPECT_NEAR(c1["tag_fps"].get<double>(), 30.0, 0.01);
  EXPECT_EQ(j["trajectory"].size(), 6u);  // frames 0..3 and 2..5 of the two windows
  ASSERT_EQ(j["windows"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["windows"][1]["latency_ms"].get<double>(), 12.5);
  EXPECT_EQ(j["service"]["state"], "running");
  EXPECT_EQ(j["refplane"]["points"].size(), 1u);
  EXPECT_EQ(j["refplane"]["views"][0]["camera"], "cam0");
  bool restart_message = false;
  for (const auto& m : j["messages"]) restart_message |= m["text"].get<std::string>().find("restarted") != std::string::npos;
  EXPECT_TRUE(restart_message);
}

TEST(ViewState, NonFiniteValuesNeverReachThePage) {
  ViewState s({}, {});
  planar_motion_t m = Window(0, 0);
  m.rms_px = std::nan("");
  m.t[1][0] = INFINITY;
  s.OnPlanar(m);
  const std::string text = s.SnapshotJson();
  EXPECT_EQ(text.find("null"), std::string::npos) << text;
  EXPECT_NO_THROW(Json::parse(text));
}

}  // namespace
}  // namespace rigrecon::view
