// rigrecon-reconstruct: the reconstruction service (docs/architecture.md §1). Live: subscribes to the rig's TAGS_ channels
// and publishes PLANAR_MOTION, REFPLANE and RECONSTRUCT_STATUS until SIGINT/SIGTERM. --replay LOG: reads an
// lcm-log in-process as fast as possible, with time taken only from the log, and writes the same results to
// --out-log and the final rig estimate to --out-json (byte-identical across runs).
#include <iostream>

#include <CLI/CLI.hpp>

#include "bus/channels.h"
#include "common/check.h"
#include "common/cli_main.h"
#include "common/logging.h"
#include "config/rig_config.h"
#include "reconstruct/service.h"

int main(int argc, char** argv) {
  CLI::App app{
      "rigrecon-reconstruct: live planar-motion and reference-plane reconstruction from the rig's tag frames.\n"
      "Live (default): LCM in, PLANAR_MOTION / REFPLANE / RECONSTRUCT_STATUS out, until SIGINT or SIGTERM.\n"
      "Replay: --replay LOG reads an lcm-log in-process (deterministic: two runs give identical output)."};
  std::string config_path, lcm_url, replay, out_log, out_json, log_level = "info";
  bool wall_timing = false, require_ok = false, print_lcm = false, print_config = false;
  app.add_option("--config", config_path, "rig YAML (docs/formats.md)")->required()->check(CLI::ExistingFile);
  app.add_option("--lcm-url", lcm_url, "LCM URL (default: lcm.url of the rig YAML); live mode only");
  app.add_option("--replay", replay, "read this lcm-log in-process instead of listening")->check(CLI::ExistingFile);
  app.add_option("--out-log", out_log, "also write every result message to this lcm-log");
  app.add_option("--out-json", out_json,
                 "write the final rig estimate and whole trajectory (rigrecon.planar_result/1) here at the end");
  app.add_flag("--wall-timing", wall_timing,
               "replay: publish the measured solve times (otherwise 0, so that the output is deterministic)");
  app.add_flag("--require-ok", require_ok, "exit 1 if the final rig estimate is not OK");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off");
  app.add_flag("--print-lcm", print_lcm,
               "print the rig's LCM URL (url=...), the regex of all its channels (channels=...) and of its tag channels "
               "(tags_channels=...) and exit "
               "(used by tools/rigrecon-record and tools/rigrecon-replay)");
  app.add_flag("--print-config", print_config,
               "print the effective rig configuration after defaults (YAML, docs/formats.md) and exit");
  rigrecon::SetCliExample(app, "rigrecon-reconstruct --config demo-out/rig/rig.yaml --replay demo-out/demo.lcm --out-json R.json");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rigrecon::CliParseErrorExit(app, e, "rigrecon-reconstruct");
  }
  try {
    rigrecon::SetLogLevel(log_level);
    const rigrecon::config::RigConfig rig = rigrecon::config::LoadRigConfig(config_path);
    if (print_config) {
      std::cout << rigrecon::config::RigConfigToYaml(rig);
      return 0;
    }
    if (print_lcm) {
      std::cout << "url=" << (lcm_url.empty() ? rig.lcm.url : lcm_url) << "\n"
                << "channels=" << rigrecon::reconstruct::RigChannelsPattern(rig) << "\n"
                << "tags_channels=" << rigrecon::bus::RegexEscape(rig.lcm.channel_prefix) << "TAGS_.*"
                << rigrecon::bus::RegexEscape(rig.lcm.channel_suffix) << "\n";
      return 0;
    }
    rigrecon::reconstruct::SolverSet solvers = rigrecon::reconstruct::MakeSolvers(rig);
    if (!replay.empty()) {
      rigrecon::reconstruct::ReplayOptions ro;
      ro.log_path = replay;
      ro.out_log = out_log;
      ro.out_json = out_json;
      ro.deterministic = !wall_timing;
      const auto s = rigrecon::reconstruct::RunReplay(rig, ro, solvers.planar.get(), solvers.refplane.get());
      if (s.log.NotALog()) throw rigrecon::InputError(replay + ": not an lcm-log (no valid event; " + s.log.Describe() + ")");
      rigrecon::GetLogger("reconstruct")
          ->info("replayed {} events: {} planar, {} refplane, {} status messages; final estimate {}", s.events, s.planar,
                 s.refplane, s.status, s.final_status);
      if (s.log.Lost()) {
        // Events were lost: the result covers only what could be read, so the replay is not a success.
        rigrecon::GetLogger("reconstruct")->error("{}: {}", replay, s.log.Describe());
        return 1;
      }
      return require_ok && s.final_status != "OK" ? 1 : 0;
    }
    rigrecon::reconstruct::LiveOptions lo;
    lo.url = lcm_url;
    lo.out_json = out_json;
    lo.out_log = out_log;
    return rigrecon::reconstruct::RunLive(rig, lo, solvers.planar.get(), solvers.refplane.get());
  } catch (const rigrecon::InputError& e) {
    std::cerr << "rigrecon-reconstruct: error: " << e.what() << "\n";
    return 2;
  }
}
