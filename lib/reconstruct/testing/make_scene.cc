// reconstruct_make_scene: writes a synthetic rig for the service's script tests and benchmarks:
// DIR/rig.yaml, DIR/tags.lcm (tag_frame_t on TAGS_<cam>, written with lcm::LogFile) and DIR/groundtruth.json.
#include <iostream>

#include <CLI/CLI.hpp>

#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/json_util.h"
#include "reconstruct/testing/synthetic_rig.h"

int main(int argc, char** argv) {
  CLI::App app{"Synthetic rig (tagged box on a plane, 4 affine cameras) as rig YAML, lcm-log and ground truth"};
  std::string dir, url = "udpm://239.255.76.67:7667?ttl=0", prefix;
  double duration = 10, noise = 0, drop = 0, fps = 30;
  int cameras = 4, window = 30, step = 10, seed = 1;
  bool offsets = false;
  app.add_option("--out", dir, "output folder (must exist)")->required();
  app.add_option("--duration", duration, "seconds");
  app.add_option("--fps", fps, "frames per second per camera");
  app.add_option("--cameras", cameras, "number of cameras");
  app.add_option("--noise", noise, "pixel noise sigma");
  app.add_option("--drop", drop, "probability of a dropped frame");
  app.add_option("--window", window, "reconstruct.window");
  app.add_option("--step", step, "reconstruct.step");
  app.add_option("--seed", seed, "random seed");
  app.add_option("--lcm-url", url, "lcm.url written to the YAML");
  app.add_option("--prefix", prefix, "lcm.channel_prefix");
  app.add_flag("--offsets", offsets, "camera clocks offset by 1-3 frame periods (configured in the YAML)");
  CLI11_PARSE(app, argc, argv);
  rigrecon::reconstruct::testing::SceneOptions so;
  so.duration_s = duration;
  so.fps = fps;
  so.num_cameras = cameras;
  so.noise_px = noise;
  so.drop_probability = drop;
  so.seed = static_cast<uint32_t>(seed);
  if (offsets) so.clock_offset_us = {33'333, -66'667, 100'000, 50'000};
  rigrecon::reconstruct::testing::SyntheticRig rig(so);
  rigrecon::config::RigConfig cfg = rig.Config(window, step);
  cfg.lcm.url = url;
  cfg.lcm.channel_prefix = prefix;
  rigrecon::io::WriteTextFile(dir + "/rig.yaml", rigrecon::config::RigConfigToYaml(cfg));
  rigrecon::reconstruct::testing::WriteLog(dir + "/tags.lcm", rig.Events(prefix));
  rigrecon::io::WriteGroundTruth(rig.GroundTruth(), dir + "/groundtruth.json");
  std::cout << rig.frames().size() << " frames, " << duration << " s\n";
  return 0;
}
