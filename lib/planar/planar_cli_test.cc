// Result JSON round trip, observations -> problem (frame matching, dropped points), and the batch commands as
// functions on generated files.
#include "planar/planar_cli.h"

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/check.h"
#include "io/json_util.h"
#include "planar/perspective_scene.h"
#include "planar/perspective_window.h"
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

PerspectiveScene NearScene(double sigma, int tags = 0) {
  PerspectiveSceneOptions o;
  o.num_cameras = 3;
  o.num_points_per_camera = 6;
  o.num_tags_per_camera = tags;
  o.num_frames = 50;
  o.camera_distance = 4.0;
  o.fov_deg = 100.0;
  o.lens = SceneLens::kMixed;
  o.noise_sigma_px = sigma;
  o.seed = 17;
  return MakePerspectiveScene(o);
}

// The perspective result: top-level model and units, per camera K, distortion (absent when none), T_camera_rig;
// every double read back bit-exactly; the reader rejects what is not a perspective camera.
TEST(PlanarResultIo, PerspectiveRoundTrip) {
  const PerspectiveScene scene = NearScene(0.5);
  PlanarPipelineOptions o;
  o.camera_model = PlanarCameraModel::kPerspective;
  o.intrinsics = IntrinsicsOf(PerspectiveSceneToObservations(scene));
  PlanarResult r = SolvePlanarWindow(scene.problem.observations, o);
  ASSERT_TRUE(r.ok()) << r.message;
  r.solution.cameras[2].perspective->intrinsics.distortion = {};  // a camera without lens distortion
  const std::string text = PlanarResultToJson(r);
  const io::Json j = io::ParseJson(text, "result");
  EXPECT_EQ(j["model"], "perspective");
  EXPECT_EQ(j["units"], "arbitrary");
  EXPECT_TRUE(j["cameras"][0].contains("distortion"));
  EXPECT_FALSE(j["cameras"][2].contains("distortion"));
  EXPECT_EQ(j["cameras"][1]["T_camera_rig"].size(), 4u);
  EXPECT_EQ(j["cameras"][1]["K"].size(), 4u);
  const PlanarResult back = ParsePlanarResult(text);
  EXPECT_EQ(back.model, PlanarCameraModel::kPerspective);
  EXPECT_EQ(back.units, r.units);
  ASSERT_EQ(back.solution.cameras.size(), r.solution.cameras.size());
  for (std::size_t k = 0; k < r.solution.cameras.size(); ++k) {
    const auto& a = r.solution.cameras[k];
    const auto& b = back.solution.cameras[k];
    ASSERT_TRUE(b.perspective.has_value());
    EXPECT_EQ(b.perspective->intrinsics, a.perspective->intrinsics);
    EXPECT_EQ(b.perspective->T_camera_rig, a.perspective->T_camera_rig);  // bit-exact: full precision
    EXPECT_EQ(b.points, a.points);
    EXPECT_EQ(b.P, a.P);
  }
  EXPECT_EQ(back.solution.angle, r.solution.angle);
  EXPECT_EQ(back.rms_px, r.rms_px);
  EXPECT_EQ(PlanarResultToJson(back), text);
  // The affine output has no "model" key (unchanged); reading it gives the affine model.
  PlanarSceneOptions ao;
  ao.num_cameras = 2;
  const PlanarResult affine = SolvePlanarWindow(MakePlanarScene(ao).problem, {});
  EXPECT_EQ(PlanarResultToJson(affine).find("\"model\""), std::string::npos);
  EXPECT_EQ(ParsePlanarResult(PlanarResultToJson(affine)).model, PlanarCameraModel::kAffine);
  // Broken perspective cameras.
  io::Json no_k = j;
  no_k["cameras"][0].erase("K");
  EXPECT_THROW(ParsePlanarResult(no_k.dump()), InputError);
  io::Json not_rigid = j;
  not_rigid["cameras"][0]["T_camera_rig"][0][0] = 2.0;
  EXPECT_THROW(ParsePlanarResult(not_rigid.dump()), InputError);
  io::Json bad_model = j;
  bad_model["model"] = "fisheye";
  EXPECT_THROW(ParsePlanarResult(bad_model.dump()), InputError);
}

// rigrecon-solve planar --model: auto picks perspective when every camera has K; perspective without K for a
// camera throws naming it (exit 2 at the command line); affine keeps the affine output. Then rigrecon-eval
// planar scores the perspective result in metres (tags) against the ground truth.
TEST(PlanarCli, ModelChoiceAndPerspectiveEval) {
  const PerspectiveScene scene = NearScene(0.0, /*tags=*/2);
  const std::string obs = TempPath("pobs.json"), truth = TempPath("ptruth.json"), out = TempPath("pout.json"),
                    ev = TempPath("peval.json");
  const io::Observations observations = PerspectiveSceneToObservations(scene);
  io::WriteObservations(observations, obs);
  io::WriteGroundTruth(PerspectiveSceneToGroundTruth(scene), truth);
  EXPECT_EQ(RunSolveCommand(obs, out, false, 0.0, true, {}, {"auto", scene.problem.tag_size}), 0);
  PlanarResult r = ReadPlanarResult(out);
  EXPECT_EQ(r.model, PlanarCameraModel::kPerspective);
  EXPECT_EQ(r.units, "m");
  EXPECT_LT(r.rms_px, 1e-6);
  EXPECT_EQ(RunEvalCommand(out, truth, ev), 0);
  const io::Json e = io::ParseJson(io::ReadTextFile(ev), "eval");
  EXPECT_EQ(e["units"], "m");
  EXPECT_LT(e["camera_position_max_m"].get<double>(), 1e-9);
  EXPECT_LT(e["camera_orientation_max_deg"].get<double>(), 1e-7);
  EXPECT_LT(e["angle_max_rad"].get<double>(), 1e-9);
  EXPECT_LT(e["points_rel"].get<double>(), 1e-9);
  EXPECT_NEAR(e["scale"].get<double>(), 1.0, 1e-12);  // not fitted
  // Without the tag size: arbitrary units, scored after fitting the scale (positions relative).
  EXPECT_EQ(RunSolveCommand(obs, out, false, 0.0, true, {}, {"perspective", 0.0}), 0);
  EXPECT_EQ(ReadPlanarResult(out).units, "arbitrary");
  EXPECT_EQ(RunEvalCommand(out, truth, ev), 0);
  const io::Json e2 = io::ParseJson(io::ReadTextFile(ev), "eval");
  EXPECT_EQ(e2["units"], "relative");
  EXPECT_FALSE(e2.contains("camera_position_max_m"));
  EXPECT_LT(e2["camera_position_rel_max"].get<double>(), 1e-9);
  // Affine on the same data: no "model" key, the affine closed form.
  RunSolveCommand(obs, out, false, 0.0, true, {}, {"affine", 0.0});
  EXPECT_EQ(ReadPlanarResult(out).model, PlanarCameraModel::kAffine);
  // A camera without K.
  io::Observations no_k = observations;
  no_k.cameras[1].K.reset();
  no_k.cameras[1].distortion = {};
  try {
    RunSolveCommand(no_k, out, false, 0.0, true, {}, {"perspective", 0.0});
    ADD_FAILURE() << "no throw";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("'" + no_k.cameras[1].id + "'"), std::string::npos) << err.what();
  }
  RunSolveCommand(no_k, out, false, 0.0, true, {}, {"auto", 0.0});
  EXPECT_EQ(ReadPlanarResult(out).model, PlanarCameraModel::kAffine);
  for (const auto& f : {obs, truth, out, ev}) std::remove(f.c_str());
}

}  // namespace
}  // namespace rigrecon::planar
