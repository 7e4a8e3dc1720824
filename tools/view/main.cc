// rigrecon-view: a live web page of the rig, served by rigrecon itself. Listens to the rig's LCM channels (or
// plays a recorded log in-process with --replay) and serves the page, its state as JSON and a WebSocket that
// pushes every change. Everything is in lib/view; this file parses flags and runs the loop.
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "bus/bus.h"
#include "common/cli_main.h"
#include "common/logging.h"
#include "common/time.h"
#include "config/rig_config.h"
#include "view/log_player.h"
#include "view/view_server.h"
#include "view/view_state.h"

int main(int argc, char** argv) {
  CLI::App app{
      "rigrecon-view: live web page of the rig (cameras, service state, motion-plane top view, per-window RMS and "
      "latency, reference-plane solution, status messages), from the LCM bus or a recorded log.\n"
      "Serves http://LISTEN/ (page), /state.json and the WebSocket /ws. It listens on 127.0.0.1 unless told "
      "otherwise: the page has no authentication (docs/deploy.md)."};
  rigrecon::SetCliExample(app, "rigrecon-view --config demo-out/rig/rig.yaml --replay demo-out/demo.lcm --loop  "
                               "# then open http://127.0.0.1:8088/");
  std::string config_path, lcm_url, listen = "127.0.0.1:8088", prefix, suffix;
  std::vector<std::string> replay;
  rigrecon::view::PlayOptions play;
  int push_ms = 200;
  app.add_option("--config", config_path, "rig YAML: cameras, LCM URL and channel names")->check(CLI::ExistingFile);
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: the rig YAML's, else LCM's default); live mode");
  app.add_option("--replay", replay, "play this lcm-log in-process instead of listening (repeat: several logs merged by time)")->check(CLI::ExistingFile);
  app.add_option("--speed", play.speed, "replay: speed multiplier (0 = as fast as possible)")->capture_default_str();
  app.add_flag("--loop", play.loop, "replay: start again at the end");
  app.add_option("--listen", listen, "address:port to serve on")->capture_default_str();
  app.add_option("--push-period-ms", push_ms, "at most one WebSocket update per this many ms")
      ->check(CLI::Range(20, 10000))->capture_default_str();
  app.add_option("--channel-prefix", prefix, "channel prefix (without --config)");
  app.add_option("--channel-suffix", suffix, "channel suffix (without --config)");
  app.callback([&] {
    std::vector<std::string> cameras;
    rigrecon::bus::ChannelNames names{prefix, suffix};
    std::string url = lcm_url;
    if (!config_path.empty()) {
      const auto rig = rigrecon::config::LoadRigConfig(config_path);
      for (const auto& c : rig.cameras) cameras.push_back(c.id);
      names = {rig.lcm.channel_prefix, rig.lcm.channel_suffix};
      if (url.empty()) url = rig.lcm.url;
    }
    if (!(play.speed >= 0)) throw rigrecon::InputError("--speed must be >= 0");
    rigrecon::view::CheckLogs(replay);
    auto log = rigrecon::GetLogger("view");
    rigrecon::view::ViewState state(names, cameras);
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &mask, nullptr);  // before any thread starts: only the signalfd sees them
    const int sfd = signalfd(-1, &mask, SFD_CLOEXEC);
    if (sfd < 0) throw rigrecon::InputError("signalfd failed");
    rigrecon::view::ViewServer server(&state, listen, push_ms);
    std::printf("rigrecon-view: serving http://%s/ (%s)\n", listen.c_str(),
                replay.empty() ? ("live, " + (url.empty() ? std::string("LCM default URL") : url)).c_str()
                               : ("replaying " + std::to_string(replay.size()) + " log(s)").c_str());
    std::fflush(stdout);
    std::atomic<bool> stop{false};
    if (!replay.empty()) {
      rigrecon::bus::MessageRouter router;
      state.Attach(&router);
      std::thread player([&] {
        try {
          rigrecon::view::PlayLogs(replay, &router, play, &stop, [&](int pass) {
            if (pass > 1) state.Note(rigrecon::NowUtime(), "view", "replay started over (pass " + std::to_string(pass) + ")");
          });
          if (!stop) state.Note(rigrecon::NowUtime(), "view", "replay finished; serving the final state");
        } catch (const std::exception& e) {
          log->error("replay: {}", e.what());
          state.Note(rigrecon::NowUtime(), "view", std::string("replay failed: ") + e.what());
        }
      });
      pollfd p{sfd, POLLIN, 0};
      while (poll(&p, 1, -1) < 0 && errno == EINTR) {
      }
      stop = true;
      player.join();
      return;
    }
    rigrecon::bus::Bus bus(url);
    state.Attach(&bus);
    pollfd fds[2] = {{sfd, POLLIN, 0}, {bus.Fileno(), POLLIN, 0}};
    while (true) {
      if (poll(fds, 2, 500) < 0 && errno != EINTR) break;
      if (fds[0].revents & POLLIN) break;
      if (fds[1].revents & POLLIN) bus.Drain();
    }
  });
  return rigrecon::RunCliApp(app, argc, argv, "rigrecon-view");
}
