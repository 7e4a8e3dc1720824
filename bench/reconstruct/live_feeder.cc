// reconstruct_live_feeder: publishes a synthetic rig's tag frames (4 cameras, 640x480 at 30 fps, not
// triggered together) on LCM in real time, stamped with the current system clock as exposure time and sent
// `--delay-ms` after exposure (the capture daemon's detection time), for the live latency benchmark.
// With --observations OBS --config RIG (e.g. rigrecon-synth --preset table --no-images): that rig's frames instead
// (testing::TagFrameEvents), every stamp moved by one shift so the first exposure is 0.5 s from now.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "bus/bus.h"
#include "common/time.h"
#include "config/rig_config.h"
#include "io/observations.h"
#include "reconstruct/testing/observation_events.h"
#include "reconstruct/testing/synthetic_rig.h"
#include "rigrecon/tag_frame_t.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Real-time synthetic tag frames on LCM"};
  std::string url, prefix;
  double duration = 20, delay_ms = 3, noise = 0.5;
  int cameras = 4;
  app.add_option("--lcm-url", url, "LCM URL")->required();
  app.add_option("--prefix", prefix, "channel prefix");
  app.add_option("--duration", duration, "seconds");
  app.add_option("--delay-ms", delay_ms, "exposure -> publish (detection time)");
  app.add_option("--noise", noise, "pixel noise sigma");
  app.add_option("--cameras", cameras, "cameras");
  std::string observations, config;
  app.add_option("--observations", observations, "a rendered rig's observations JSON (with --config)");
  app.add_option("--config", config, "that rig's YAML (channel names, tag roles)");
  CLI11_PARSE(app, argc, argv);
  if (!observations.empty()) {
    if (config.empty()) {
      std::fprintf(stderr, "reconstruct_live_feeder: --observations needs --config\n");
      return 2;
    }
    const auto rig_cfg = rigrecon::config::LoadRigConfig(config);
    const auto events = rigrecon::reconstruct::testing::TagFrameEvents(rigrecon::io::ReadObservations(observations), rig_cfg);
    if (events.empty()) return 2;
    int64_t first = INT64_MAX;
    std::vector<rigrecon::tag_frame_t> frames(events.size());
    for (std::size_t i = 0; i < events.size(); ++i) {
      frames[i].decode(events[i].data.data(), 0, static_cast<int>(events[i].data.size()));
      first = std::min(first, frames[i].utime);
    }
    const int64_t shift = rigrecon::NowUtime() + 500'000 - first;
    const int64_t delay_us = static_cast<int64_t>(delay_ms * 1000);
    rigrecon::bus::Bus bus(url);
    std::size_t sent = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      frames[i].utime += shift;
      if (duration > 0 && frames[i].utime - shift - first > static_cast<int64_t>(duration * 1e6)) break;
      const int64_t wait = frames[i].utime + delay_us - rigrecon::NowUtime();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
      sent += bus.Publish(events[i].channel, frames[i]) ? 1 : 0;
    }
    std::printf("published %zu of %zu frames\n", sent, frames.size());
    return 0;
  }
  rigrecon::reconstruct::testing::SceneOptions so;
  so.duration_s = duration;
  so.num_cameras = cameras;
  so.noise_px = noise;
  so.start_utime = rigrecon::NowUtime() + 500'000;
  so.transport_delay_us = static_cast<int64_t>(delay_ms * 1000);
  const rigrecon::reconstruct::testing::SyntheticRig rig(so);
  rigrecon::bus::Bus bus(url);
  const rigrecon::bus::ChannelNames names{prefix, ""};
  std::size_t sent = 0;
  for (std::size_t i = 0; i < rig.frames().size(); ++i) {
    const int64_t wait = rig.arrival()[i] - rigrecon::NowUtime();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
    sent += bus.Publish(names.Tags(rig.frames()[i].camera_id), rig.frames()[i]) ? 1 : 0;
  }
  std::printf("published %zu of %zu frames\n", sent, rig.frames().size());
  return 0;
}
