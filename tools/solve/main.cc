// rigrecon-solve: batch solvers on an observations JSON file.
//   rigrecon-solve planar   --in OBS.json --out RESULT.json [--refine]
//   rigrecon-solve refplane --in OBS.json --reference ID,ID,ID,ID --out RESULT.json [--metric] [--refine]
// Each solver library registers its own subcommand (RegisterSolveCommand); this file only dispatches.
#include <CLI/CLI.hpp>

#include "common/cli_main.h"
#include "planar/planar_cli.h"
#include "refplane/refplane_cli.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-solve: batch reconstruction from observations JSON (docs/formats.md)"};
  app.require_subcommand(1);
  rigrecon::SetCliExample(app, "rigrecon-solve planar --in demo-out/rig/observations.json --out R.json --refine");
  rigrecon::planar::RegisterSolveCommand(app);
  rigrecon::refplane::RegisterSolveCommand(app);
  return rigrecon::RunCliApp(app, argc, argv, "rigrecon-solve");
}
