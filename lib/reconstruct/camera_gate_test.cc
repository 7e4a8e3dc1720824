// CameraResidualGate and PerCameraRmsPx (issue 14 item 9): exact residuals of a known estimate, a camera
// whose observations were doubled with an offset copy is gated, and readmitted once it is clean again.
#include "reconstruct/camera_gate.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace rigrecon::reconstruct {
namespace {

// Two cameras looking at a 4-point object turning about e3, five frames; observations exact.
void MakeWindow(planar::PlanarMotionSolution* est, io::Observations* obs) {
  est->axis = Eigen::Vector3d::UnitZ();
  est->angle.resize(5);
  est->t.resize(2, 5);
  for (int f = 0; f < 5; ++f) {
    est->utimes.push_back(1000 * (f + 1));
    est->angle[f] = 0.2 * f;
    est->t.col(f) = Eigen::Vector2d(0.1 * f, -0.05 * f);
  }
  for (int k = 0; k < 2; ++k) {
    planar::PlanarCameraSolution c;
    c.id = "cam" + std::to_string(k);
    c.P << 400, 10 * k, 30, 320, -20, 380, 50 + 10 * k, 240;
    c.rho = 400;
    c.SetPoint("1:0", {0.1, 0.2, 0.0});
    c.SetPoint("1:1", {-0.3, 0.1, 0.5});
    c.SetPoint("1:2", {0.2, -0.2, 1.0});
    c.SetPoint("1:3", {0, 0, 0.3});
    est->cameras.push_back(c);
    obs->cameras.push_back({c.id, 640, 480, std::nullopt, {}});
  }
  for (std::size_t f = 0; f < est->utimes.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(est->angle[fi], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (const auto& c : est->cameras) {
      io::ObservationFrame frame{est->utimes[f], c.id, {}};
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
        const std::string& id = c.point_ids[n];
        const Eigen::Vector3d s = c.points.col(static_cast<Eigen::Index>(n));
        const Eigen::Vector3d X = R * s + est->plane_basis * est->t.col(fi);
        frame.points[id] = c.P.leftCols<3>() * X + c.P.col(3);
      }
      obs->frames.push_back(frame);
    }
  }
}

TEST(CameraGate, PerCameraRmsIsExactAndSeesAnOffsetCopy) {
  planar::PlanarMotionSolution est;
  io::Observations obs;
  MakeWindow(&est, &obs);
  auto rms = PerCameraRmsPx(est, obs);
  ASSERT_EQ(rms.size(), 2u);
  EXPECT_NEAR(rms["cam0"], 0.0, 1e-9);
  EXPECT_NEAR(rms["cam1"], 0.0, 1e-9);
  // cam1's points moved by (3, 4) px in every frame: rms exactly 5.
  for (auto& frame : obs.frames) {
    if (frame.camera != "cam1") continue;
    for (auto& [id, uv] : frame.points) uv += Eigen::Vector2d(3, 4);
  }
  rms = PerCameraRmsPx(est, obs);
  EXPECT_NEAR(rms["cam0"], 0.0, 1e-9);
  EXPECT_NEAR(rms["cam1"], 5.0, 1e-9);
}

TEST(CameraGate, AJumpIsGatedAndTheCameraComesBack) {
  CameraResidualGate gate;
  for (int w = 0; w < 10; ++w) EXPECT_TRUE(gate.Judge({{"cam0", 1.1}, {"cam3", 1.2}}).empty());
  // cam3 attacked: 3-6 px. Gated every time; cam0 unaffected.
  for (double r : {3.5, 6.0, 4.7}) EXPECT_EQ(gate.Judge({{"cam0", 1.2}, {"cam3", r}}), std::set<std::string>{"cam3"});
  EXPECT_EQ(gate.gated(), 3);
  // The attack stops: readmitted at once, and its history was not raised by the attack.
  EXPECT_TRUE(gate.Judge({{"cam0", 1.1}, {"cam3", 1.3}}).empty());
  EXPECT_EQ(gate.Judge({{"cam3", 4.0}}), std::set<std::string>{"cam3"});
  EXPECT_EQ(gate.Judge({{"cam0", NAN}}), std::set<std::string>{"cam0"});
  // Noise-level windows are never gated even when the history is tiny.
  CameraResidualGate quiet;
  quiet.Judge({{"a", 0.01}});
  EXPECT_TRUE(quiet.Judge({{"a", 1.5}}).empty());
}

}  // namespace
}  // namespace rigrecon::reconstruct
