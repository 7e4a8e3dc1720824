// The error policy of every rigrecon command line at one place (STYLE.md, three tiers): parse, run the chosen
// callback, and turn bad input (InputError) into a message and exit 2, an unexpected exception into exit 3,
// and a failed requested check (SetExitCodeOfLastCommand) into its code.
#pragma once

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "common/check.h"

namespace rigrecon {

inline int RunCliApp(CLI::App& app, int argc, char** argv, const char* tool) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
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
