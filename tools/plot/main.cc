// rigrecon-plot: PNG top view of a planar result (cameras, trajectory, points) against ground truth, and PLY.
//   rigrecon-plot --result planar_result.json [--truth groundtruth.json] --out topview.png [--ply points.ply]
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/check.h"
#include "common/cli_main.h"
#include "io/groundtruth.h"
#include "io/json_util.h"
#include "planar/planar_result_io.h"
#include "viz/topview.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-plot: top view of a planar reconstruction against ground truth (PNG), points as PLY"};
  std::string result, truth_path, out, ply, title, stats_json;
  int size = 900;
  app.add_option("--result", result, "planar result JSON (rigrecon.planar_result/1)")->required();
  app.add_option("--truth", truth_path, "ground truth JSON (rigrecon.groundtruth/1)");
  app.add_option("--out", out, "PNG to write");
  app.add_option("--ply", ply, "PLY of the reconstructed object points to write");
  app.add_option("--size", size, "image side in pixels")->check(CLI::Range(200, 8000));
  app.add_option("--title", title, "title line");
  app.add_option("--stats-json", stats_json, "write the fit statistics (trajectory RMS, camera direction errors) as JSON");
  rigrecon::SetCliExample(app, "rigrecon-plot --result demo-out/planar_result.json --truth demo-out/groundtruth.json --out top.png");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rigrecon::CliParseErrorExit(app, e, "rigrecon-plot");
  }
  try {
    if (out.empty() && ply.empty()) throw rigrecon::InputError("nothing to do: give --out and/or --ply");
    const rigrecon::planar::PlanarResult est = rigrecon::planar::ReadPlanarResult(result);
    std::optional<rigrecon::io::GroundTruth> truth;
    if (!truth_path.empty()) truth = rigrecon::io::ReadGroundTruth(truth_path);
    if (!out.empty()) {
      rigrecon::viz::TopViewOptions options;
      options.size_px = size;
      options.title = title;
      const auto stats = rigrecon::viz::RenderTopView(est, truth ? &*truth : nullptr, options, out);
      if (!stats_json.empty()) {
        nlohmann::json j = {{"format", "rigrecon.topview_stats/1"}, {"trajectory_rms", stats.trajectory_rms},
                            {"trajectory_scale", stats.trajectory_scale}, {"mirrored", stats.mirrored},
                            {"frames_compared", stats.frames_compared},
                            {"camera_direction_error_deg", stats.camera_direction_error_deg}};
        rigrecon::io::WriteTextFile(stats_json, rigrecon::io::DumpJson(j, 2) + "\n");
      }
      std::printf("wrote %s (%d frames compared, trajectory RMS %.4g, scale %.4g%s)\n", out.c_str(),
                  stats.frames_compared, stats.trajectory_rms, stats.trajectory_scale, stats.mirrored ? ", mirrored" : "");
    }
    if (!ply.empty()) {
      rigrecon::viz::WritePly(est, ply);
      std::printf("wrote %s\n", ply.c_str());
    }
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "rigrecon-plot: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
