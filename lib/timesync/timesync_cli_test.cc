// rigrecon-solve planar --estimate-time-offsets as a function on generated files: offsets and their std in the
// result, the result's frames on the first camera's utimes, the reconstruction after synchronisation as exact as
// with synchronised input, and the statuses of the degenerate cases (docs/formats.md, docs/math.md §D.2); with
// perspective cameras in the perspective model (§D.5).
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

#include "common/check.h"
#include "planar/planar_cli.h"
#include "io/json_util.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_window.h"
#include "planar/planar_alignment.h"
#include "planar/planar_result_io.h"
#include "timesync/synchronise.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("timesync_cli_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

SyncSceneOptions Rig(uint32_t seed) { return SyncRig({12'000, -23'456, 38'765, 51'234}, {0.0, 0.37, 0.81, 0.5}, seed); }

TEST(TimesyncCli, EstimatesOffsetsThenSolvesSynchronisedExactly) {
  SyncSceneOptions o = Rig(11);
  o.cameras[2].drop_fraction = 0.1;
  const SyncScene scene = MakeSyncScene(o);
  const std::string in = TempPath("obs.json"), out = TempPath("result.json");
  io::WriteObservations(scene.observations, in);
  // Without the flag: as before (frames matched by identical utime; there are none).
  EXPECT_THROW(planar::RunSolveCommand(in, out, false, 0.0, true), InputError);
  ASSERT_EQ(planar::RunSolveCommand(in, out, false, 0.0, true, {true, 200000.0}), 0);
  const planar::PlanarResult r = planar::ReadPlanarResult(out);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.clock_offsets.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& c = r.clock_offsets.at(scene.observations.cameras[k].id);
    EXPECT_NEAR(c.offset_us, scene.true_offset_us[k], 1.0) << k;
    if (k == 0) {
      EXPECT_EQ(c.offset_us, 0.0);
      EXPECT_EQ(c.std_us, 0.0);
    } else {
      EXPECT_TRUE(std::isfinite(c.std_us) && c.std_us > 0.0);
    }
  }
  // Frames: the first camera's utimes that every other camera covers (a few at the ends are not covered).
  ASSERT_GE(r.solution.utimes.size(), scene.truth.utimes.size() - 12);
  for (const int64_t u : r.solution.utimes)
    EXPECT_TRUE(std::binary_search(scene.truth.utimes.begin(), scene.truth.utimes.end(), u));
  const planar::PlanarErrors e = planar::EvaluatePlanarSolution(r.solution, scene.truth);
  ASSERT_TRUE(e.valid) << e.message;
  EXPECT_LE(e.angle_max_rad, 1e-6);
  EXPECT_LE(e.t_rel, 1e-6);
  EXPECT_LE(e.points_rel, 1e-6);
  EXPECT_LE(e.camera_rel, 1e-6);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

// A near, wide, distorted rig (every camera has K: the model is perspective): the offsets are estimated in the
// perspective model (docs/math.md §D.5), within 1 us noise-free, and the reconstruction afterwards is exact.
TEST(TimesyncCli, PerspectiveRigEstimatesOffsetsInThePerspectiveModel) {
  PerspectiveSyncSceneOptions o;
  o.geometry.num_cameras = 4;
  o.geometry.num_points_per_camera = 8;
  o.geometry.camera_distance = 6.0;
  o.geometry.lens = planar::SceneLens::kMixed;
  o.duration_s = 5.0;
  o.seed = 21;
  for (const auto& [offset, phase] : std::vector<std::pair<int64_t, double>>{{7'000, 0.0}, {-24'321, 0.4}, {36'789, 0.75}, {51'000, 0.2}}) {
    SyncCameraSpec c;
    c.clock_offset_us = offset;
    c.phase_frames = phase;
    o.cameras.push_back(c);
  }
  o.cameras[2].drop_fraction = 0.1;
  const PerspectiveSyncScene scene = MakePerspectiveSyncScene(o);
  const std::string in = TempPath("obs_p.json"), out = TempPath("result_p.json");
  io::WriteObservations(scene.observations, in);
  ASSERT_EQ(planar::RunSolveCommand(in, out, true, 0.0, true, {true, 200000.0}), 0);
  const planar::PlanarResult r = planar::ReadPlanarResult(out);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.model, planar::PlanarCameraModel::kPerspective);
  ASSERT_EQ(r.clock_offsets.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& c = r.clock_offsets.at(scene.observations.cameras[k].id);
    EXPECT_NEAR(c.offset_us, scene.true_offset_us[k], 1.0) << k;
    if (k > 0) {
      EXPECT_TRUE(std::isfinite(c.std_us) && c.std_us > 0.0);
    }
  }
  planar::PerspectivePlanarSolution estimate;
  std::vector<camera::CameraModel> intrinsics;
  ASSERT_TRUE(planar::ToPerspectiveSolution(r.solution, &estimate, &intrinsics));
  const planar::PerspectiveErrors e = planar::EvaluatePerspectiveSolution(estimate, scene.truth);
  ASSERT_TRUE(e.valid) << e.message;
  EXPECT_LE(e.angle_max_rad, 1e-6);
  EXPECT_LE(e.t_rel, 1e-6);
  EXPECT_LE(e.points_rel, 1e-6);
  EXPECT_LE(e.camera_orientation_max_deg, 1e-4);
  EXPECT_GE(e.num_frames, 130);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

TEST(TimesyncCli, DegenerateAndOutOfRangeExitOneWithTheStatus) {
  const std::string in = TempPath("obs_d.json"), out = TempPath("result_d.json");
  SyncSceneOptions o = Rig(12);
  o.motion = SyncMotion::kSpinAndCircle;
  io::WriteObservations(MakeSyncScene(o).observations, in);
  EXPECT_EQ(planar::RunSolveCommand(in, out, false, 0.0, true, {true, 200000.0}), 1);
  EXPECT_EQ(io::ParseJson(io::ReadTextFile(out), out)["status"], "OFFSETS_UNOBSERVABLE");
  io::WriteObservations(MakeSyncScene(Rig(13)).observations, in);
  EXPECT_EQ(planar::RunSolveCommand(in, out, false, 0.0, true, {true, 30000.0}), 1);  // true offsets up to 39 ms
  const io::Json r = io::ParseJson(io::ReadTextFile(out), out);
  EXPECT_EQ(r["status"], "OFFSET_OUT_OF_RANGE");
  EXPECT_FALSE(r["message"].get<std::string>().empty());
  std::filesystem::remove(in);
  std::filesystem::remove(out);
}

TEST(Synchronise, ResamplingIsExactForQuinticTracks) {
  io::Observations obs;
  obs.cameras = {{"a", 10, 10, std::nullopt, {}}, {"b", 10, 10, std::nullopt, {}}};
  auto track = [](double t) {
    return Eigen::Vector2d(1 + 2 * t - 0.5 * t * t + 0.1 * t * t * t - 0.02 * std::pow(t, 5), 3 - t * t);
  };
  for (int f = 0; f < 30; ++f) {
    obs.frames.push_back({1'000'000 + 100'000 * f, "a", {{"p", track(f * 0.1)}}});
    if (f == 12) continue;  // a dropped frame of b
    const int64_t exposure = 1'000'000 + 100'000 * f + 37'000;  // rig time (= a's clock)
    obs.frames.push_back({exposure + 5'000, "b", {{"p", track((exposure - 1'000'000) * 1e-6)}}});
  }
  const io::Observations s = SynchroniseObservations(obs, {0.0, 5'000.0});
  int n = 0;
  for (const auto& f : s.frames) {
    if (f.camera != "b") continue;
    ASSERT_EQ(f.points.count("p"), 1u);
    EXPECT_LE((f.points.at("p") - track((f.utime - 1'000'000) * 1e-6)).norm(), 1e-8) << f.utime;
    ++n;
  }
  EXPECT_GE(n, 22);
}

}  // namespace
}  // namespace rigrecon::timesync
