// Continuity (MATH A.9): a window solved in a random gauge is mapped back onto the rig estimate exactly, for
// both handedness signs; poses from the accumulated cameras are exact; keyframes spread wider than the last F.
#include "reconstruct/continuity.h"

#include <cmath>
#include <deque>

#include <gtest/gtest.h>

#include "reconstruct/keyframes.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::OracleSolver;
using testing::SceneOptions;
using testing::SyntheticRig;

// Ground truth as a rig model: the true cameras and every object point for every camera.
RigModel TruthModel(const SyntheticRig& rig) {
  RigModel m;
  for (int k = 0; k < rig.options().num_cameras; ++k) {
    PlanarCamera c;
    c.id = rig.CameraId(k);
    c.P = rig.P(k);
    c.rho = rig.P(k).row(0).leftCols<3>().norm();
    c.points = rig.object_points();
    m.cameras[c.id] = c;
    m.camera_weight[c.id] = 1;
  }
  m.windows_merged = 1;
  return m;
}

io::Observations WindowObservations(const SyntheticRig& rig, int64_t t0, int frames, int64_t dt) {
  io::Observations obs;
  for (int k = 0; k < rig.options().num_cameras; ++k) {
    obs.cameras.push_back({rig.CameraId(k), 640, 480, std::nullopt, {}});
    for (int f = 0; f < frames; ++f) {
      io::ObservationFrame of;
      of.utime = t0 + f * dt;
      of.camera = rig.CameraId(k);
      for (const auto& [id, s] : rig.object_points()) of.points[id] = rig.Project(k, s, of.utime);
      obs.frames.push_back(of);
    }
  }
  return obs;
}

TEST(Continuity, RandomGaugeWindowsAreMappedBackExactly) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  const RigModel truth = TruthModel(rig);
  OracleSolver oracle(&rig);
  int seen_eps[2] = {0, 0};
  for (int w = 0; w < 12; ++w) {
    const int64_t t0 = so.start_utime + 1'000'000 + 977'777 * w;
    PlanarEstimate e = oracle.Solve(WindowObservations(rig, t0, 20, 50'000), {});
    ASSERT_TRUE(e.ok());
    ToAxisFrame(&e);
    const RigAlignment al = AlignToRig(e, truth);
    ASSERT_TRUE(al.ok) << al.message;
    ++seen_eps[al.eps > 0 ? 0 : 1];
    EXPECT_LT(al.camera_rel_error, 1e-12);
    const PlanarEstimate a = ApplyAlignment(e, al);
    for (const PlanarCamera& c : a.cameras) {
      const PlanarCamera& g = truth.cameras.at(c.id);
      EXPECT_LT((c.P - g.P).norm(), 1e-9 * g.P.norm()) << c.id;
      for (const auto& [id, s] : c.points) EXPECT_LT((s - g.points.at(id)).norm(), 1e-10) << id;
    }
    for (std::size_t f = 0; f < a.utimes.size(); ++f) {
      EXPECT_NEAR(std::remainder(a.angles[f] - rig.Angle(a.utimes[f]), 2 * M_PI), 0, 1e-10);
      EXPECT_LT((a.t[f] - rig.Translation(a.utimes[f])).norm(), 1e-10);
    }
  }
  EXPECT_GT(seen_eps[0], 0);  // both handedness signs occurred
  EXPECT_GT(seen_eps[1], 0);
  EXPECT_LT(oracle.max_self_check_px(), 1e-9);
}

TEST(Continuity, NoCommonCameraIsReportedNotGuessed) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  RigModel truth = TruthModel(rig);
  OracleSolver oracle(&rig);
  PlanarEstimate e = oracle.Solve(WindowObservations(rig, so.start_utime, 20, 50'000), {});
  for (auto& c : e.cameras) c.id += "_other";
  const RigAlignment al = AlignToRig(e, truth);
  EXPECT_FALSE(al.ok);
  EXPECT_EQ(al.common_cameras, 0);
}

TEST(Continuity, MergingAlignedWindowsKeepsTheTruth) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  OracleSolver oracle(&rig);
  RigModel model;
  for (int w = 0; w < 5; ++w) {
    PlanarEstimate e = oracle.Solve(WindowObservations(rig, so.start_utime + 500'000 * w, 20, 40'000), {});
    ToAxisFrame(&e);
    if (model.empty()) {
      MergeIntoRig(e, &model);
    } else {
      const RigAlignment al = AlignToRig(e, model);
      ASSERT_TRUE(al.ok);
      MergeIntoRig(ApplyAlignment(e, al), &model);
    }
  }
  EXPECT_EQ(model.windows_merged, 5);
  // The model is the truth in the first window's gauge: aligning it to the truth leaves no residual.
  PlanarEstimate as_estimate;
  for (const auto& [id, c] : model.cameras) as_estimate.cameras.push_back(c);
  const RigAlignment al = AlignToRig(as_estimate, TruthModel(rig));
  ASSERT_TRUE(al.ok);
  EXPECT_LT(al.camera_rel_error, 1e-9);
}

TEST(PoseFromCameras, ExactPoseFromTheTrueCameras) {
  SceneOptions so;
  so.duration_s = 1;
  SyntheticRig rig(so);
  const RigModel truth = TruthModel(rig);
  std::vector<std::string> ids;
  for (int k = 0; k < 4; ++k) ids.push_back(rig.CameraId(k));
  for (int64_t t : {so.start_utime, so.start_utime + 3'456'789, so.start_utime + 9'000'001}) {
    std::vector<sync::PointMap> obs(4);
    for (int k = 0; k < 4; ++k) {
      for (const auto& [id, s] : rig.object_points()) obs[static_cast<std::size_t>(k)][id] = rig.Project(k, s, t);
    }
    const auto pose = PoseFromCameras(truth, ids, obs, t);
    ASSERT_TRUE(pose);
    EXPECT_NEAR(std::remainder(pose->angle - rig.Angle(t), 2 * M_PI), 0, 1e-10);
    EXPECT_LT((pose->t - rig.Translation(t)).norm(), 1e-10);
    EXPECT_LT(pose->rms_px, 1e-9);
  }
  // Two observations (4 equations for 4 unknowns) are refused: no redundancy.
  std::vector<sync::PointMap> few(4);
  few[0]["0:0"] = rig.Project(0, rig.object_points().at("0:0"), so.start_utime);
  few[1]["0:1"] = rig.Project(1, rig.object_points().at("0:1"), so.start_utime);
  EXPECT_FALSE(PoseFromCameras(truth, ids, few, so.start_utime));
}

TEST(Keyframes, SpreadWiderInAngleThanTheLastFrames) {
  SceneOptions so;
  so.duration_s = 12;
  SyntheticRig rig(so);
  // History: 300 synchronised frames (10 s at 30 Hz) of exact observations.
  std::deque<sync::SyncedFrame> history;
  for (int n = 0; n < 300; ++n) {
    sync::SyncedFrame f;
    f.utime = so.start_utime + n * 33'333;
    f.points.resize(4);
    for (int k = 0; k < 4; ++k) {
      for (const auto& [id, s] : rig.object_points()) {
        if (id[0] == '0' || id[0] == '1') f.points[static_cast<std::size_t>(k)][id] = rig.Project(k, s, f.utime);
      }
    }
    f.num_cameras_present = 4;
    history.push_back(f);
  }
  const int F = 30;
  const KeyframeSelection sel = SelectKeyframes(history, F, 0.9);
  ASSERT_EQ(static_cast<int>(sel.indices.size()), F);
  EXPECT_EQ(sel.indices.back(), 299);  // the newest frame is always in
  auto range = [&](const std::vector<int>& idx) {
    double lo = 1e9, hi = -1e9;
    for (int i : idx) {
      lo = std::min(lo, rig.Angle(history[static_cast<std::size_t>(i)].utime));
      hi = std::max(hi, rig.Angle(history[static_cast<std::size_t>(i)].utime));
    }
    return hi - lo;
  };
  std::vector<int> last;
  for (int i = 300 - F; i < 300; ++i) last.push_back(i);
  const double spread = range(sel.indices), consecutive = range(last);
  EXPECT_GT(spread, 3 * consecutive) << spread << " vs " << consecutive;
  EXPECT_GT(sel.min_spacing_px, 0);
}

}  // namespace
}  // namespace rigrecon::reconstruct
