// rigrecon-planar-scene: writes a synthetic planar-motion scene (observations + ground truth JSON) for the batch
// tools (lib/planar/planar_scene.h).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/check.h"
#include "common/cli_main.h"
#include "io/groundtruth.h"
#include "io/observations.h"
#include "planar/planar_scene.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-planar-scene: synthetic planar-motion scene with ground truth"};
  rigrecon::planar::PlanarSceneOptions o;
  std::string obs_path, truth_path, motion = "spread", camera = "affine";
  app.add_option("--observations", obs_path, "observations JSON to write")->required();
  app.add_option("--truth", truth_path, "ground truth JSON to write")->required();
  app.add_option("--cameras", o.num_cameras, "K");
  app.add_option("--points", o.num_points_per_camera, "points per camera");
  app.add_option("--frames", o.num_frames, "F");
  app.add_option("--noise", o.noise_sigma_px, "pixel noise sigma");
  app.add_option("--seed", o.seed, "random seed");
  app.add_option("--motion", motion, "spread|smooth|translation|turntable|circle|line|few_angles");
  app.add_option("--camera", camera, "affine|perspective");
  app.add_option("--distance", o.camera_distance, "camera distance (perspective)");
  rigrecon::SetCliExample(app, "rigrecon-planar-scene --observations obs.json --truth truth.json --cameras 3 --noise 0.5");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rigrecon::CliParseErrorExit(app, e, "rigrecon-planar-scene");
  }
  using rigrecon::planar::SceneMotion;
  const std::pair<const char*, SceneMotion> motions[] = {
      {"spread", SceneMotion::kSpread},           {"smooth", SceneMotion::kSmooth},
      {"translation", SceneMotion::kPureTranslation}, {"turntable", SceneMotion::kFixedCentre},
      {"circle", SceneMotion::kCircle},           {"line", SceneMotion::kStraightLine},
      {"few_angles", SceneMotion::kFewAngles}};
  bool found = false;
  for (const auto& [name, m] : motions)
    if (motion == name) o.motion = m, found = true;
  if (!found || (camera != "affine" && camera != "perspective") || o.num_cameras < 1 || o.num_frames < 1 ||
      o.num_points_per_camera < 0) {
    std::fprintf(stderr, "rigrecon-planar-scene: error: bad --motion, --camera, --cameras, --frames or --points\n");
    return 2;
  }
  o.camera = camera == "affine" ? rigrecon::planar::SceneCamera::kAffine : rigrecon::planar::SceneCamera::kPerspective;
  try {
    const auto scene = rigrecon::planar::MakePlanarScene(o);
    rigrecon::io::WriteObservations(rigrecon::planar::SceneToObservations(scene), obs_path);
    rigrecon::io::WriteGroundTruth(rigrecon::planar::SceneToGroundTruth(scene), truth_path);
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "rigrecon-planar-scene: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
