// rigrecon-logstat: summary of a rig's lcm-log (frames and gaps per camera, last capture and reconstruction
// status, solver outcomes) as JSON on stdout or into a file.
//   rigrecon-logstat LOG [--json OUT.json] [--channel-prefix P] [--channel-suffix S]
// Exit 0; 1 when the log is damaged (the summary covers the valid events; "log_damage" says what was skipped);
// 2 when it cannot be read or holds no valid event at all (not an lcm-log).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/check.h"
#include "common/cli_main.h"
#include "io/json_util.h"
#include "monitor/log_summary.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-logstat: summarise an lcm-log of a rig"};
  std::string log, json_out;
  rigrecon::bus::ChannelNames names;
  app.add_option("log", log, "lcm-log file")->required();
  app.add_option("--json", json_out, "write the summary here instead of stdout");
  app.add_option("--channel-prefix", names.prefix, "channel prefix of the rig");
  app.add_option("--channel-suffix", names.suffix, "channel suffix of the rig");
  rigrecon::SetCliExample(app, "rigrecon-logstat demo-out/demo.lcm --json log_summary.json");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return rigrecon::CliParseErrorExit(app, e, "rigrecon-logstat");
  }
  try {
    const rigrecon::monitor::LogSummary summary = rigrecon::monitor::SummarizeLog(log, names);
    if (summary.log.NotALog()) {
      std::fprintf(stderr, "rigrecon-logstat: error: %s: not an lcm-log (no valid event; %s)\n", log.c_str(),
                   summary.log.Describe().c_str());
      return 2;
    }
    const std::string text = rigrecon::monitor::LogSummaryToJson(summary);
    if (json_out.empty()) std::fputs(text.c_str(), stdout);
    else rigrecon::io::WriteTextFile(json_out, text);
    if (summary.log.Lost()) {
      // The summary covers what could be read; exit 1 says that some of the log could not.
      std::fprintf(stderr, "rigrecon-logstat: %s: %s\n", log.c_str(), summary.log.Describe().c_str());
      return 1;
    }
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "rigrecon-logstat: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
