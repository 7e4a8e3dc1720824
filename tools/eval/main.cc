// rigrecon-eval: scores a result against ground truth.
//   rigrecon-eval planar   --result RESULT.json --truth TRUTH.json [--json OUT.json]
//   rigrecon-eval refplane --result RESULT.json --truth TRUTH.json [--json OUT.json]
// Each solver library registers its own subcommand (RegisterEvalCommand); this file only dispatches.
#include <CLI/CLI.hpp>

#include "common/cli_main.h"
#include "planar/planar_cli.h"
#include "refplane/refplane_cli.h"

int main(int argc, char** argv) {
  CLI::App app{"rigrecon-eval: score a result against ground truth after the gauge alignment of docs/math.md §A.9 / B.9"};
  app.require_subcommand(1);
  rigrecon::SetCliExample(app, "rigrecon-eval planar --result R.json --truth demo-out/rig/groundtruth.json");
  rigrecon::planar::RegisterEvalCommand(app);
  rigrecon::refplane::RegisterEvalCommand(app);
  return rigrecon::RunCliApp(app, argc, argv, "rigrecon-eval");
}
