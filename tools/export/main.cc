// rigrecon-export: a result (planar or reference-plane) in the formats other tools read. All work is in
// lib/exporter (export_scene.h: what a result holds; writers.h: the formats).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/cli_main.h"
#include "exporter/export_scene.h"
#include "exporter/writers.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-export: a result in the formats other tools read (docs/formats.md \"Exporting\").\n"
               "kalibr: camchain YAML; opencv: a folder of calibration YAMLs with T_camera_rig; ros: a folder of "
               "camera_info YAMLs + tf.yaml; colmap: a text model folder; ply: points, one colour per camera.\n"
               "Affine planar results have no pinhole camera: they go to opencv (P_affine) and ply only."};
  rigrecon::SetCliExample(app, "rigrecon-export --result demo-out/planar_result.json --format ply --tag-size 0.08 "
                               "--out points.ply");
  std::string result, format, out, observations;
  double tag_size = 0;
  app.add_option("--result", result, "rigrecon.planar_result/1 or rigrecon.refplane_result/1")->required()
      ->check(CLI::ExistingFile);
  app.add_option("--format", format, "kalibr | opencv | ros | colmap | ply")->required();
  app.add_option("--out", out, "file (kalibr, ply) or folder (opencv, ros, colmap) to write")->required();
  app.add_option("--observations", observations, "observations JSON the result came from (image sizes)")
      ->check(CLI::ExistingFile);
  app.add_option("--tag-size", tag_size, "scale to metres: the tags' squares are this many metres across");
  app.callback([&] {
    rigrecon::exporter::ExportScene scene = rigrecon::exporter::LoadExportScene(result, observations);
    if (tag_size != 0) rigrecon::exporter::ScaleToTagSize(&scene, tag_size);
    rigrecon::exporter::WriteExport(scene, format, out);
    std::printf("rigrecon-export: %s, %zu cameras, %zu points -> %s (%s); units: %s\n", scene.model.c_str(),
                scene.cameras.size(), scene.points.size(), out.c_str(), format.c_str(), scene.units.c_str());
  });
  return rigrecon::RunCliApp(app, argc, argv, "rigrecon-export");
}
