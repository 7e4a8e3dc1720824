// The command-line convention of every rigrecon program at one place (STYLE.md, three tiers; README "Programs"):
//   --help prints the usage with one worked example (SetCliExample) on stdout and exits 0 without doing
//   anything; a bad flag or bad input (CLI::ParseError other than help, InputError) prints ONE line
//   "<tool>: error: <what>" on stderr and exits 2 (never CLI11's own 105/106/109); an unexpected exception
//   exits 3; a failed requested check (SetExitCodeOfLastCommand) exits with its code.
#pragma once

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/check.h"

namespace rigrecon {

// Appends "Example:" and the command line to the --help text of `app` (a program or a subcommand).
inline void SetCliExample(CLI::App& app, const std::string& example) { app.footer("\nExample:\n  " + example); }

// What a program does with a CLI::ParseError: help (and --version) -> printed, 0; anything else -> one line, 2.
// An unknown flag is named first: CLI11 checks required options before it looks at what it could not parse, so
// `tool --in-file x` would otherwise say "--in is required" about a typo.
inline int CliParseErrorExit(CLI::App& app, const CLI::ParseError& e, const char* tool) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
  if (e.get_exit_code() != static_cast<int>(CLI::ExitCodes::ExtrasError) && !app.get_allow_extras()) {
    std::vector<std::string> extras;
    for (const std::string& arg : app.remaining(true))
      if (arg.size() > 1 && arg[0] == '-') extras.push_back(arg);  // the flags (their values follow them)
    if (!extras.empty()) {
      std::fprintf(stderr, "%s: error: %s (see --help)\n", tool, CLI::ExtrasError(extras).what());
      return 2;
    }
  }
  std::fprintf(stderr, "%s: error: %s (see --help)\n", tool, e.what());
  return 2;
}

inline int RunCliApp(CLI::App& app, int argc, char** argv, const char* tool) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return CliParseErrorExit(app, e, tool);
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", tool, e.what());
    return 3;
  }
  return ExitCodeOfLastCommand();
}

}  // namespace rigrecon
