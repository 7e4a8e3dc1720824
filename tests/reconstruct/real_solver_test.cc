// The service with the real solvers (lib/planar, lib/refplane) on noise-free synthetic tag frames: the final
// rig estimate and the whole trajectory against the ground truth after the A.9 gauge alignment
// (planar::EvaluatePlanarSolution), and a camera restart with the real solver.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "planar/planar_alignment.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

planar::PlanarMotionSolution Truth(const testing::SyntheticRig& rig, const std::vector<int64_t>& utimes) {
  planar::PlanarMotionSolution s;
  s.utimes = utimes;
  s.angle.resize(static_cast<Eigen::Index>(utimes.size()));
  s.t.resize(2, static_cast<Eigen::Index>(utimes.size()));
  for (std::size_t f = 0; f < utimes.size(); ++f) {
    s.angle[static_cast<Eigen::Index>(f)] = rig.Angle(utimes[f]);
    s.t.col(static_cast<Eigen::Index>(f)) = rig.Translation(utimes[f]);
  }
  for (int k = 0; k < rig.options().num_cameras; ++k) {
    planar::PlanarCameraSolution c;
    c.id = rig.CameraId(k);
    c.P = rig.P(k);
    c.rho = rig.P(k).row(0).leftCols<3>().norm();
    for (const auto& [id, x] : rig.object_points()) c.SetPoint(id, x);
    s.cameras.push_back(c);
  }
  return s;
}

struct Result {
  MemorySink sink;
  planar::PlanarResult estimate;
  ReconstructorStats stats;
};

Result RunService(const testing::SyntheticRig& rig, const config::RigConfig& cfg) {
  Result r;
  SolverSet solvers = MakeSolvers(cfg);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  Reconstructor rec(cfg, opt, solvers.planar.get(), solvers.refplane.get(), &r.sink, [&now] { return now; });
  rec.Attach(&router);
  std::vector<Event> events;
  for (const auto& e : rig.Events()) events.push_back({e.timestamp, e.channel, e.data});
  ReplayEvents(events, &router, &rec, &now);
  r.estimate = rec.RigEstimate();
  r.stats = rec.stats();
  return r;
}

TEST(RealSolvers, NoiseFreeRunRecoversCamerasAndTrajectory) {
  testing::SceneOptions so;
  so.duration_s = 10;
  testing::SyntheticRig rig(so);
  const Result r = RunService(rig, rig.Config(30, 10));
  ASSERT_TRUE(r.estimate.ok()) << r.estimate.message;
  const planar::PlanarErrors err =
      planar::EvaluatePlanarSolution(r.estimate.solution, Truth(rig, r.estimate.solution.utimes));
  ASSERT_TRUE(err.valid) << err.message;
  std::printf("real solvers, noise-free: %ld windows (%ld OK, %ld merged, %ld re-anchored), %zu poses: "
              "angle max %.2e rad, t_rel %.2e, camera_rel %.2e, points_rel %.2e, trajectory RMS %.4f px\n",
              static_cast<long>(r.stats.windows), static_cast<long>(r.stats.windows_ok),
              static_cast<long>(r.stats.windows_merged), static_cast<long>(r.stats.reanchored), r.estimate.solution.utimes.size(),
              err.angle_max_rad, err.t_rel, err.camera_rel, err.points_rel, r.estimate.rms_px);
  // Error left: linear interpolation of the tracks between non-triggered exposures, and the early windows.
  EXPECT_LT(err.angle_max_rad, 0.02);
  EXPECT_LT(err.t_rel, 0.02);
  EXPECT_LT(err.camera_rel, 0.01);
  EXPECT_LT(r.estimate.rms_px, 0.5);
  EXPECT_GE(r.estimate.solution.utimes.size(), 200u);
  // Statuses other than OK are published (the first windows, before the motion spans rank 5).
  int not_ok = 0;
  for (const auto& m : r.sink.planar) not_ok += m.status != 0;
  EXPECT_EQ(not_ok, r.stats.windows - r.stats.windows_ok);
  // The reference-plane solver ran on the rig's reference tag at most once per second of message time.
  EXPECT_GE(r.stats.refplane_solves, 5);
  EXPECT_LE(r.stats.refplane_solves, 11);
}

}  // namespace
}  // namespace rigrecon::reconstruct
