// The service's reference-plane solve on a calibrated rig (rigrecon-synth's `table` preset: 4 cameras 1.2-2.5 m,
// radtan lenses with k1 ~ -0.3 and one fisheye, the rig YAML gives every camera's OpenCV calibration and the
// world tags' size): the corners are undistorted, the solve is metric from the reference tag's square, refined
// through the lens, and refplane_t carries the cameras' poses and the world tags' corners in metres in the
// reference tag's plane frame (docs/math.md §B.14, docs/formats.md). Against the renderer's truth: exact when
// noise-free, millimetres with noise; an uncalibrated rig keeps the projective solve.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/observations.h"
#include "reconstruct/reconstructor.h"
#include "reconstruct/service.h"
#include "reconstruct/solver_inputs.h"
#include "reconstruct/testing/observation_events.h"
#include "refplane/refplane_metric_frame.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace rigrecon::reconstruct {
namespace {

namespace fs = std::filesystem;

// The reference tag's plane frame (refplane_t.lcm) from the truth's corners: T_world_reference.
Eigen::Matrix4d ReferenceFrame(const io::GroundTruth& gt, int tag) {
  std::array<Eigen::Vector3d, 4> c;
  for (int k = 0; k < 4; ++k) c[static_cast<std::size_t>(k)] = gt.world_points.at(std::to_string(tag) + ":" + std::to_string(k));
  return refplane::SquareTagFrame(c);
}

// The planar solver is not under test here (perspective_service_test covers it): every window fails at once, and
// the reference-plane solves, scheduled independently of the planar result, run as in the service.
class NoPlanar : public PlanarWindowSolver {
 public:
  planar::PlanarResult Solve(const io::Observations&, const planar::PlanarPipelineOptions&) override {
    return planar::FailedPlanarResult(planar::PlanarMotionStatus::kNumericalFailure, "planar solver not under test");
  }
};

struct Errors {
  int solves = 0, metric = 0, ok = 0;
  int corners = 0;             // world-tag corners compared (last solve)
  int points = 0;              // points of the last solve
  double corner_rms_m = 0, corner_max_m = 0;
  double position_max_m = 0, orientation_max_deg = 0;
  std::string last_status, last_message;
};

// Replays the rig's observations through the service with the real solvers and scores the last refplane_t
// against the truth, in the reference tag's frame (no alignment: the frame is part of the interface).
Errors RunTable(double noise_px, int max_object_frames, bool calibrated, double duration_s = 5,
               bool estimate_clocks = false) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = duration_s;
  so.observation_noise_px = noise_px;
  const fs::path dir = fs::temp_directory_path() / ("refplane_metric_service_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  struct Cleanup {
    fs::path dir;
    ~Cleanup() { fs::remove_all(dir); }
  } cleanup{dir};  // the service checks the intrinsics files when it starts
  synth::WriteRig(so, dir.string(), /*images=*/false);
  config::RigConfig cfg = config::LoadRigConfig((dir / "rig.yaml").string());
  const io::Observations obs = io::ReadObservations((dir / "observations.json").string());
  const io::GroundTruth gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  EXPECT_TRUE(cfg.tags.reference_id.has_value());
  EXPECT_GT(cfg.tags.world_tag_size, 0);
  for (const auto& c : cfg.cameras) EXPECT_TRUE(c.model.has_value()) << c.id;
  if (!calibrated)
    for (auto& c : cfg.cameras) c.model.reset();
  cfg.reconstruct.refplane_max_object_frames = max_object_frames;
  cfg.reconstruct.refplane_period_us = 1'000'000;
  // The rendered cameras are in step and the rig YAML says so: trusted as configured unless estimated live.
  cfg.reconstruct.clock.estimate = estimate_clocks;

  SolverSet solvers = MakeSolvers(cfg);
  NoPlanar planar;
  MemorySink sink;
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  Reconstructor rec(cfg, opt, &planar, solvers.refplane.get(), &sink, [&now] { return now; });
  rec.Attach(&router);
  ReplayEvents(testing::TagFrameEvents(obs, cfg), &router, &rec, &now);

  Errors e;
  e.solves = static_cast<int>(sink.refplane.size());
  std::vector<double> ms = rec.stats().refplane_ms;  // wall clock per solve (inputs + solve), not asserted
  std::sort(ms.begin(), ms.end());
  if (!ms.empty()) std::printf("reference-plane solve wall ms: median %.1f, max %.1f\n", ms[ms.size() / 2], ms.back());
  for (const refplane_t& m : sink.refplane) {
    e.metric += m.frame_kind == "metric";
    e.ok += m.status == 0;
    EXPECT_EQ(m.T_camera_world.size(), static_cast<std::size_t>(m.num_views));
    EXPECT_EQ(m.units, m.frame_kind == "metric" ? "m" : "arbitrary");
  }
  if (sink.refplane.empty()) return e;
  const refplane_t& m = sink.refplane.back();
  e.last_status = m.status_name;
  e.last_message = m.message;
  e.points = m.num_points;
  std::printf("last refplane_t: %s (%s), linear %s, refine %s, %d views, %d points, rms %.4f px, predicted error "
              "%.3g, %s\n",
              m.status_name.c_str(), m.frame_kind.c_str(), m.linear_status_name.c_str(), m.refine_outcome.c_str(),
              m.num_views, m.num_points, m.rms_px, m.predicted_error, m.message.c_str());
  if (m.frame_kind != "metric") {
    for (const auto& T : m.T_camera_world)
      for (double v : T) EXPECT_EQ(v, 0.0);
    return e;
  }
  const Eigen::Matrix4d T_world_ref = ReferenceFrame(gt, *cfg.tags.reference_id);
  const Eigen::Matrix4d T_ref_world = T_world_ref.inverse();
  double sum = 0;
  for (int i = 0; i < m.num_points; ++i) {
    const std::string& id = m.point_ids[static_cast<std::size_t>(i)];
    if (id.find('@') != std::string::npos || id.find(":c") != std::string::npos) continue;  // object points, centres
    auto it = gt.world_points.find(id);
    if (it == gt.world_points.end()) continue;
    const Eigen::Vector3d truth = (T_ref_world * it->second.homogeneous()).head<3>();
    const Eigen::Vector3d est(m.points[static_cast<std::size_t>(i)][0], m.points[static_cast<std::size_t>(i)][1],
                              m.points[static_cast<std::size_t>(i)][2]);
    const double d = (est - truth).norm();
    sum += d * d;
    e.corner_max_m = std::max(e.corner_max_m, d);
    ++e.corners;
  }
  e.corner_rms_m = e.corners ? std::sqrt(sum / e.corners) : 0;
  for (int j = 0; j < m.num_views; ++j) {
    const refplane_view_t& v = m.views[static_cast<std::size_t>(j)];
    const io::TruthCamera* c = gt.FindCamera(v.camera_id);
    if (c == nullptr || !c->T_camera_world) {
      ADD_FAILURE() << v.camera_id << " has no truth";
      continue;
    }
    const Eigen::Matrix4d truth = *c->T_camera_world * T_world_ref;  // T_camera_ref
    Eigen::Matrix4d est;
    for (int k = 0; k < 16; ++k) est(k / 4, k % 4) = m.T_camera_world[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)];
    const Eigen::Matrix3d dR = est.topLeftCorner<3, 3>() * truth.topLeftCorner<3, 3>().transpose();
    e.orientation_max_deg = std::max(e.orientation_max_deg, Eigen::AngleAxisd(dR).angle() * 180 / M_PI);
    const Eigen::Vector3d ce = -est.topLeftCorner<3, 3>().transpose() * est.topRightCorner<3, 1>();
    const Eigen::Vector3d ct = -truth.topLeftCorner<3, 3>().transpose() * truth.topRightCorner<3, 1>();
    e.position_max_m = std::max(e.position_max_m, (ce - ct).norm());
    // The published centre is the pose's.
    EXPECT_LT((ce - Eigen::Vector3d(v.center[0], v.center[1], v.center[2])).norm(), 1e-9);
  }
  std::printf("sigma %.2f px, %d object frames: %d solves (%d metric, %d OK); %d world-tag corners: RMS %.3g mm, max "
              "%.3g mm; cameras: position max %.3g mm, orientation max %.3g deg\n",
              noise_px, max_object_frames, e.solves, e.metric, e.ok, e.corners, 1000 * e.corner_rms_m,
              1000 * e.corner_max_m, 1000 * e.position_max_m, e.orientation_max_deg);
  return e;
}

TEST(RefplaneMetricService, NoiseFreeTableRigIsExactInTheReferenceFrame) {
  // Static tags only (object points are interpolated to the synchronisation grid, not exact for a moving box).
  const Errors e = RunTable(0.0, /*max_object_frames=*/0, /*calibrated=*/true);
  ASSERT_GT(e.solves, 0);
  EXPECT_EQ(e.metric, e.solves);
  EXPECT_EQ(e.ok, e.solves) << e.last_message;
  EXPECT_GE(e.corners, 12);  // the reference and the world tags
  EXPECT_LT(e.corner_max_m, 1e-6);
  EXPECT_LT(e.position_max_m, 1e-6);
  EXPECT_LT(e.orientation_max_deg, 1e-6);
}

TEST(RefplaneMetricService, NoisyTableRigGivesMillimetres) {
  // sigma 0.5 px per corner and frame, object points of 2 keyframes in the solve (the service's default).
  // Measured (this seed): corners RMS 1.84 mm, max 2.91 mm; cameras 8.1 mm, 0.23 deg (the static tags are
  // averaged over the window's keyframes; a camera's position along its viewing direction is the weakest). Over
  // seeds 1-7: corner RMS median 2.1 mm, worst 4.9 mm (docs/math.md §B.14).
  const Errors e = RunTable(0.5, /*max_object_frames=*/2, /*calibrated=*/true);
  ASSERT_GT(e.solves, 0);
  EXPECT_EQ(e.metric, e.solves);
  EXPECT_EQ(e.ok, e.solves) << e.last_message;
  EXPECT_GE(e.corners, 12);
  EXPECT_LT(e.corner_rms_m, 0.003);
  EXPECT_LT(e.corner_max_m, 0.006);
  EXPECT_LT(e.position_max_m, 0.02);
  EXPECT_LT(e.orientation_max_deg, 0.5);
}

TEST(RefplaneMetricService, UncalibratedRigKeepsTheProjectiveSolve) {
  const Errors e = RunTable(0.0, /*max_object_frames=*/2, /*calibrated=*/false, /*duration_s=*/3);
  ASSERT_GT(e.solves, 0);
  EXPECT_EQ(e.metric, 0);
}

TEST(RefplaneMetricService, ObjectPointsWaitForConfirmedClocks) {
  // Live clock estimation on, nothing confirmed yet in 3 s: the object points (one static scene only if the
  // cameras saw them at the same instant) stay out of the solve and the message says why.
  const Errors e = RunTable(0.0, /*max_object_frames=*/2, /*calibrated=*/true, /*duration_s=*/3,
                            /*estimate_clocks=*/true);
  ASSERT_GT(e.solves, 0);
  EXPECT_EQ(e.ok, e.solves) << e.last_message;
  EXPECT_NE(e.last_message.find("object points left out"), std::string::npos) << e.last_message;
  EXPECT_EQ(e.points, 20);  // the reference and 3 world tags: 4 corners and the centre each
  EXPECT_LT(e.corner_max_m, 1e-6);
}

}  // namespace
}  // namespace rigrecon::reconstruct
