// rigrecon-import: detections of another tool (apriltag_ros / TagSLAM-style CSV or JSON), of the capture daemon
// (--json-out lines) or an lcm-log -> observations JSON (rigrecon.observations/1) with the tag roles, for
// rigrecon-solve. All conversion is in lib/interop (detections.h).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/cli_main.h"
#include "config/rig_config.h"
#include "interop/detections.h"
#include "interop/tag_roles.h"
#include "io/observations.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-import: detections from other tools -> observations JSON (docs/formats.md, \"Importing\")"};
  rigrecon::SetCliExample(app, "rigrecon-import --in tagslam_detections.csv --pixel-origin opencv --object-ids 0-5 "
                               "--world-ids 20-23 --out obs.json");
  rigrecon::interop::ImportOptions o;
  std::string in, out, config, object_ids, world_ids, image_size;
  int reference_id = -1;
  app.add_option("--in", in, "detections: CSV, JSON, capture JSON lines, lcm-log")->required()->check(CLI::ExistingFile);
  app.add_option("--out", out, "observations JSON to write")->required();
  app.add_option("--format", o.format, "auto | csv | json | capture | lcm | observations (default: by content)");
  app.add_option("--pixel-origin", o.pixel_origin,
                 "apriltag: pixel (0,0) covers [0,1)^2, as libapriltag and rigrecon | opencv: its centre is (0,0)");
  app.add_option("--time-scale", o.foreign.time_scale_us,
                 "µs per unit of the time column (default: decimals are seconds, integers µs)");
  app.add_option("--image-size", image_size, "WxH of every camera (foreign files rarely say), e.g. 1280x720");
  app.add_option("--config", config, "rig YAML: tag roles and channel names (a log)");
  app.add_option("--object-ids", object_ids, "tags on the moving object, e.g. 0-5 (wins over --config)");
  app.add_option("--world-ids", world_ids, "static tags");
  app.add_option("--reference-id", reference_id, "the reference-plane tag");
  bool raw_times = false;
  app.add_flag("--raw-times", raw_times,
               "keep every camera's own frame times (default: resampled onto one common grid, as the service does)");
  app.callback([&] {
    using rigrecon::InputError;
    if (!image_size.empty()) {
      if (std::sscanf(image_size.c_str(), "%dx%d", &o.foreign.width, &o.foreign.height) != 2 || o.foreign.width <= 0 ||
          o.foreign.height <= 0) {
        throw InputError("--image-size must be WxH, e.g. 1280x720");
      }
    }
    rigrecon::io::TagRoles roles;
    if (!config.empty()) {
      const auto rig = rigrecon::config::LoadRigConfig(config);
      o.names = {rig.lcm.channel_prefix, rig.lcm.channel_suffix};
      o.sync = rigrecon::interop::SyncSettingsOf(rig);
      roles = {rig.tags.object_ids, rig.tags.world_ids, rig.tags.reference_id};
    }
    auto ids = [](const std::string& s, const char* what) {
      const auto set = rigrecon::interop::ParseIdList(s, what);
      return std::vector<int>(set.begin(), set.end());
    };
    if (raw_times) o.sync.resample = false;
    if (!object_ids.empty()) roles.object_ids = ids(object_ids, "--object-ids");
    if (!world_ids.empty()) roles.world_ids = ids(world_ids, "--world-ids");
    if (reference_id >= 0) roles.reference_id = reference_id;
    if (!roles.object_ids.empty() || !roles.world_ids.empty() || roles.reference_id) o.tags = roles;
    const auto obs = rigrecon::interop::ImportDetectionsFile(in, o);
    rigrecon::io::WriteObservations(obs, out);
    std::printf("rigrecon-import: %zu cameras, %zu frames -> %s%s\n", obs.cameras.size(), obs.frames.size(),
                out.c_str(), obs.tags ? " (with tag roles)" : " (no tag roles: give --object-ids or --config)");
  });
  return rigrecon::RunCliApp(app, argc, argv, "rigrecon-import");
}
