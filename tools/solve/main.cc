// rigrecon-solve: batch solvers on an observations JSON file.
//   rigrecon-solve planar   --in OBS.json --out RESULT.json [--refine]
//   rigrecon-solve refplane --in OBS.json --reference ID,ID,ID,ID --out RESULT.json [--metric] [--refine]
// Each solver library registers its own subcommand (RegisterSolveCommand); this file only dispatches.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "common/check.h"
#if RIGRECON_HAVE_PLANAR_CLI
#include "planar/planar_cli.h"
#endif
#if RIGRECON_HAVE_REFPLANE_CLI
#include "refplane/refplane_cli.h"
#endif

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-solve: batch reconstruction from observations JSON (docs/formats.md)"};
  app.require_subcommand(1);
#if RIGRECON_HAVE_PLANAR_CLI
  rigrecon::planar::RegisterSolveCommand(app);
#endif
#if RIGRECON_HAVE_REFPLANE_CLI
  rigrecon::refplane::RegisterSolveCommand(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "rigrecon-solve: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigrecon-solve: internal error: %s\n", e.what());
    return 3;
  }
  return rigrecon::ExitCodeOfLastCommand();
}
