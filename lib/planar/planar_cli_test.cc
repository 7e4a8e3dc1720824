// Result JSON round trip, observations -> problem (frame matching, dropped points), and the batch commands as
// functions on generated files.
#include "planar/planar_cli.h"

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/check.h"
#include "planar/planar_alignment.h"
#include "planar/planar_result_io.h"
#include "planar/planar_scene.h"

namespace rigrecon::planar {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("planar_cli_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(PlanarResultIo, RoundTrip) {
  PlanarSceneOptions o;
  o.num_cameras = 2;
  o.num_points_per_camera = 4;
  const PlanarScene scene = MakePlanarScene(o);
  PlanarResult r = SolvePlanarWindow(scene.problem, {});
  ASSERT_TRUE(r.ok()) << r.BriefReport();
  r.dropped_points = {"7:c"};
  r.ambiguities.push_back({PlanarAmbiguity::kPointHeightsUnobservable, "cam1"});
  const PlanarResult back = ParsePlanarResult(PlanarResultToJson(r));
  EXPECT_EQ(back.status, PlanarMotionStatus::kOk);
  EXPECT_EQ(back.AmbiguityStrings(), r.AmbiguityStrings());
  EXPECT_EQ(back.AmbiguityStrings().back(), "point_heights_unobservable:cam1");
  EXPECT_EQ(back.dropped_points, r.dropped_points);
  EXPECT_EQ(back.solution.utimes, r.solution.utimes);
  EXPECT_EQ(back.singular_values, r.singular_values);
  EXPECT_EQ(PlanarResultToJson(back), PlanarResultToJson(r));  // nothing lost in the file
  const PlanarErrors e = EvaluatePlanarSolution(back.solution, scene.truth);
  EXPECT_LE(e.angle_max_rad, 1e-9);
  EXPECT_LE(e.points_rel, 1e-9);
  EXPECT_THROW(ParsePlanarResult("{\"format\": \"rigrecon.planar_result/2\"}"), InputError);
  EXPECT_THROW(ParsePlanarResult("{\"format\": \"rigrecon.planar_result/1\", \"status\": \"OK\"}"), InputError);
  std::string unknown = PlanarResultToJson(r);
  unknown.replace(unknown.find("\"OK\""), 4, "\"MAYBE\"");
  EXPECT_THROW(ParsePlanarResult(unknown), InputError);
}

TEST(PlanarResultIo, BuildProblemMatchesFramesAndDropsMissingPoints) {
  PlanarSceneOptions o;
  o.num_cameras = 2;
  o.num_points_per_camera = 3;
  o.num_frames = 20;
  const PlanarScene scene = MakePlanarScene(o);
  io::Observations obs = SceneToObservations(scene);
  // Shuffle frame order, remove one point from one frame, add a frame only one camera has.
  std::reverse(obs.frames.begin(), obs.frames.end());
  const std::string victim = obs.frames[3].points.begin()->first;
  obs.frames[3].points.erase(victim);
  io::ObservationFrame extra = obs.frames[0];
  extra.utime = 999;
  obs.frames.push_back(extra);
  const PlanarProblemBuild build = BuildPlanarProblem(obs);
  ASSERT_TRUE(build.ok) << build.message;
  const PlanarMotionProblem& p = build.problem;
  const std::vector<std::string>& dropped = build.dropped;
  EXPECT_EQ(p.utimes.size(), 20u);
  EXPECT_TRUE(std::is_sorted(p.utimes.begin(), p.utimes.end()));
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0], victim);
  int total = 0;
  for (const auto& c : p.cameras) total += static_cast<int>(c.point_ids.size());
  EXPECT_EQ(total, 5);
  const PlanarProblemBuild& counts = build;
  EXPECT_EQ(counts.num_frames_given, 21);  // 20 + the extra utime only one camera has
  EXPECT_EQ(counts.num_frames_used, 20);
  EXPECT_EQ(counts.num_points_given, 6);
  EXPECT_EQ(counts.num_points_used, 5);
  EXPECT_EQ(counts.dropped_detail.size(), 1u);
  obs.frames.push_back(obs.frames[1]);  // duplicate (camera, utime)
  const PlanarProblemBuild b = BuildPlanarProblem(obs);  // never throws (real-time path): a value
  EXPECT_FALSE(b.ok);
  EXPECT_NE(b.message.find("two frames"), std::string::npos) << b.message;
}

TEST(PlanarCli, SolveAndEvalOnGeneratedFiles) {
  PlanarSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 5;
  o.noise_sigma_px = 0.5;
  const PlanarScene scene = MakePlanarScene(o);
  const std::string obs = TempPath("obs.json"), truth = TempPath("truth.json"), out = TempPath("out.json"),
                    ev = TempPath("eval.json");
  io::WriteObservations(SceneToObservations(scene), obs);
  io::WriteGroundTruth(SceneToGroundTruth(scene), truth);
  EXPECT_EQ(RunSolveCommand(obs, out, true, 0.0, true), 0);
  const PlanarResult r = ReadPlanarResult(out);
  EXPECT_EQ(r.status, PlanarMotionStatus::kOk);
  EXPECT_LT(r.rms_px, r.rms_closed_form_px + 1e-12);
  EXPECT_EQ(RunEvalCommand(out, truth, ev), 0);
  const PlanarErrors e = EvaluatePlanarSolution(r.solution, TruthToSolution(io::ReadGroundTruth(truth)));
  EXPECT_LT(e.angle_max_rad, 0.05);
  EXPECT_THROW(RunSolveCommand(TempPath("missing.json"), out, false, 0.0, true), InputError);
  for (const auto& f : {obs, truth, out, ev}) std::remove(f.c_str());
}

}  // namespace
}  // namespace rigrecon::planar
