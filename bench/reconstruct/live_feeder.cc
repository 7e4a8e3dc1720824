// reconstruct_live_feeder: publishes a synthetic rig's tag frames (4 cameras, 640x480 at 30 fps, not
// triggered together) on LCM in real time, stamped with the current system clock as exposure time and sent
// `--delay-ms` after exposure (the capture daemon's detection time), for the live latency benchmark.
#include <chrono>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "bus/bus.h"
#include "common/time.h"
#include "reconstruct/testing/synthetic_rig.h"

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
  CLI11_PARSE(app, argc, argv);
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
