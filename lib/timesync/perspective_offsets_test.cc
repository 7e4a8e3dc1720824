// Clock offsets refined in the perspective model (docs/math.md §D.5): the interpolation's accuracy against frame
// rate, exact recovery noise-free on near distorted rigs, degenerate motion (with noise: perspective_offsets_noise_test).
#include "timesync/perspective_offsets.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "timesync/perspective_offsets_testing.h"
#include "timesync/synchronise.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {
namespace {

// A noise-free scene of the table-like rig (perspective_offsets_testing.h) lasting `duration_s`.
PerspectiveSyncScene TableScene(const std::vector<int64_t>& offsets_us, const std::vector<double>& phases,
                                uint32_t seed, double duration_s) {
  PerspectiveSyncSceneOptions o = TableRig(offsets_us, phases, seed);
  o.duration_s = duration_s;
  return MakePerspectiveSyncScene(o);
}

// Against the true motion (only the interpolation between camera 0's frames is approximate), started 2 ms off.
double InterpolationError(double fps, int tangent_points) {
  PerspectiveSyncSceneOptions o = TableRig({0, 23'456, -31'234, 41'111}, {0.0, 0.37, 0.81, 0.5}, 3);
  o.duration_s = 4.0;
  for (auto& c : o.cameras) c.fps = fps;
  const PerspectiveSyncScene scene = MakePerspectiveSyncScene(o);
  PerspectiveOffsetOptions po;
  po.tangent_points = tangent_points;
  po.Check();
  std::vector<double> offsets = scene.true_offset_us;
  for (std::size_t k = 1; k < offsets.size(); ++k) offsets[k] += 2000.0;
  TimeOffsetSummary s;
  planar::PerspectivePlanarSolution start = scene.truth;
  EXPECT_TRUE(RefineOffsetsInBundleAdjustment(scene.problem, scene.intrinsics, po, 0, &start, &offsets, &s)) << s.message;
  double worst = 0.0;
  for (std::size_t k = 1; k < offsets.size(); ++k) worst = std::max(worst, std::abs(offsets[k] - scene.true_offset_us[k]));
  std::printf("fps %.0f, %d-point tangents: worst offset error %.4g us (%s)\n", fps, tangent_points, worst,
              s.BriefReport().c_str());
  return worst;
}

TEST(PerspectiveOffsets, InterpolationErrorAgainstFrameRate) {
  // Cubic Hermite with 5-point tangents is O(h^4): the error falls ~16x per doubling of the frame rate;
  // Catmull-Rom (3-point tangents) is O(h^3).
  const double e15 = InterpolationError(15.0, 5), e30 = InterpolationError(30.0, 5), e60 = InterpolationError(60.0, 5);
  const double c30 = InterpolationError(30.0, 3);
  EXPECT_LT(e30, 1.0);
  EXPECT_LT(e60, e30);
  EXPECT_LT(e30, e15);
  EXPECT_LT(e30, c30);
}

TEST(PerspectiveOffsets, NoiseFreeExactAfterAlternation) {
  const PerspectiveSyncScene scene = TableScene({5000, 28'400, -36'700, 17'900}, {0, 0.31, 0.77, 0.5}, 4, 5.0);
  PerspectiveOffsetOptions po;
  po.Check();
  PerspectiveOffsetSummary s;
  io::Observations sync;
  ASSERT_TRUE(EstimatePerspectiveOffsets(scene.observations, po, SolveOptions(scene), &s, &sync)) << s.BriefReport();
  std::printf("%s\n  start: %s\n", s.BriefReport().c_str(), s.start.BriefReport().c_str());
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_NEAR(s.offsets.cameras[k].offset_us, scene.true_offset_us[k], 1.0) << k;
    EXPECT_GT(s.offsets.cameras[k].std_us, 0.0);
  }
}

// A motion whose function space is shift-invariant (docs/math.md §D.2) leaves the offsets unobservable in the
// perspective model too (X_c is linear in [cos al, sin al, t1, t2, 1]): the batch path reports it, with and without
// noise (its affine start judges the motion's subspace); the bundle adjustment alone reports it noise-free (with
// noise its free motion nodes fit the noise and the curvature is spurious: docs/math.md §D.5).
TEST(PerspectiveOffsets, DegenerateMotionsReported) {
  for (const SyncMotion motion : {SyncMotion::kStraightLine, SyncMotion::kSpinAndCircle}) {
    for (const double sigma : {0.0, 0.5}) {
      PerspectiveSyncSceneOptions o = TableRig({0, 31'000, -22'000, 47'000}, {0.0, 0.4, 0.2, 0.9}, 6, sigma);
      o.motion = motion;
      o.duration_s = 4.0;
      const PerspectiveSyncScene scene = MakePerspectiveSyncScene(o);
      PerspectiveOffsetOptions po;
      po.Check();
      PerspectiveOffsetSummary ps;
      io::Observations sync;
      EXPECT_FALSE(EstimatePerspectiveOffsets(scene.observations, po, SolveOptions(scene), &ps, &sync));
      std::printf("motion %d sigma %.1f: %s\n", static_cast<int>(motion), sigma, ps.BriefReport().c_str());
      EXPECT_EQ(ps.offsets.status, TimeOffsetStatus::kOffsetsUnobservable) << ps.BriefReport();
      if (sigma > 0.0) continue;
      std::vector<double> offsets = scene.true_offset_us;
      planar::PerspectivePlanarSolution start = scene.truth;
      TimeOffsetSummary s;
      EXPECT_FALSE(RefineOffsetsInBundleAdjustment(scene.problem, scene.intrinsics, po, 0, &start, &offsets, &s));
      EXPECT_EQ(s.status, TimeOffsetStatus::kOffsetsUnobservable) << s.BriefReport();
    }
  }
}

// A start whose point lies behind its camera (the live service's start from the first 5 s of the table rig's tracks
// placed 2 of 100 briefly seen points there): the point is left out and named in the message, the rest of the
// adjustment recovers the offsets as exactly as without it. It failed "Residual and Jacobian evaluation failed"
// (NUMERICAL_FAILURE) before, since Ceres cannot start from an infeasible point.
TEST(PerspectiveOffsets, PointBehindItsCameraAtTheStartIsLeftOut) {
  const PerspectiveSyncScene scene = TableScene({0, 23'456, -31'234, 41'111}, {0.0, 0.37, 0.81, 0.5}, 3, 4.0);
  PerspectiveOffsetOptions po;
  po.Check();
  planar::PerspectivePlanarSolution start = scene.truth;
  // Camera 1's first point, moved 0.3 units behind the camera at frame 0 (rig frame: X = [Rz(al) s_xy + t; s_z]).
  planar::PerspectiveCameraSolution& cam = start.cameras[1];
  const Eigen::Matrix3d R = cam.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d C = -R.transpose() * cam.T_camera_rig.topRightCorner<3, 1>();
  const Eigen::Vector3d X = C - 0.3 * R.transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector2d s_xy = Eigen::Rotation2Dd(-start.angle[0]) * (X.head<2>() - start.t.col(0));
  cam.points.col(0) = Eigen::Vector3d(s_xy.x(), s_xy.y(), X.z());
  ASSERT_LT((cam.T_camera_rig * Eigen::Vector4d(X.x(), X.y(), X.z(), 1.0)).z(), 0.0);
  std::vector<double> offsets = scene.true_offset_us;
  for (std::size_t k = 1; k < offsets.size(); ++k) offsets[k] += 2000.0;
  TimeOffsetSummary s;
  ASSERT_TRUE(RefineOffsetsInBundleAdjustment(scene.problem, scene.intrinsics, po, 0, &start, &offsets, &s))
      << s.BriefReport();
  EXPECT_NE(s.message.find("1 point track(s) left out"), std::string::npos) << s.message;
  EXPECT_EQ(s.cameras[1].num_points, 7);
  EXPECT_EQ(s.cameras[2].num_points, 8);
  for (std::size_t k = 1; k < offsets.size(); ++k) EXPECT_NEAR(offsets[k], scene.true_offset_us[k], 1.0) << k;
}

}  // namespace
}  // namespace rigrecon::timesync
