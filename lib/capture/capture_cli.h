// rigrecon-capture's command line as a library (services/capture/main.cc only calls RunCaptureMain), so the
// tests can parse flags and run the daemon in-process.
#pragma once

#include <string>
#include <vector>

#include "capture/capture_daemon.h"

namespace rigrecon::capture {

struct CaptureCommandLine {
  DaemonOptions options;
  std::string config_path;       // --config (rig YAML), "" = none
  std::string log_level = "info";
};

// Parses argv (argv[0] is the program name). Settings come from defaults, then the rig YAML (--config), then
// the flags given explicitly. Throws InputError for bad configuration and CLI::ParseError for bad syntax or
// --help (the caller prints it via CLI::App::exit).
CaptureCommandLine ParseCaptureCommandLine(const std::vector<std::string>& args);

// The whole program: parse, install SIGINT/SIGTERM/SIGHUP handlers, run. Exit codes: 0 done (or --help),
// 2 bad configuration or flags, 3 internal error.
int RunCaptureMain(int argc, char** argv);

}  // namespace rigrecon::capture
