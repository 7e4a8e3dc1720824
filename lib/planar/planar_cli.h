// Subcommands of the batch tools (tools/solve, tools/eval pick them up automatically):
//   rigrecon-solve planar --in OBS.json|CAPTURE.jsonl|LOG.lcm --out RESULT.json [--config RIG.yaml] [--object-ids IDS]
//                         [--refine] [--noise-sigma PX] [--no-up] [--estimate-time-offsets [--max-offset-us N]]
//                         [--model perspective|affine|auto] [--tag-size M]
//   rigrecon-eval  planar --result RESULT.json --truth TRUTH.json [--json OUT.json]
// Bad input throws rigrecon::InputError (exit 2); a solve whose status is not OK writes the result with its status
// and sets exit code 1.
#pragma once

#include <CLI/CLI.hpp>

#include "io/observations.h"

namespace rigrecon::planar {

void RegisterSolveCommand(CLI::App& app);
void RegisterEvalCommand(CLI::App& app);

// --estimate-time-offsets: camera clock offsets from the tracks (lib/timesync: docs/math.md §D.2 with the affine
// model, §D.5 in the perspective model, i.e. when every camera has K), then the solve on the observations resampled
// onto the first camera's utimes. A status other than OK exits 1 with that status.
struct PlanarSolveTimeOffsets {
  bool estimate = false;
  double max_offset_us = 200000.0;  // bound on |offset| relative to the first camera
};

// --model (docs/formats.md): "auto" (perspective when every camera has K), "perspective" (throws InputError naming a
// camera without K: exit 2), "affine". --tag-size: side of the object tags' border square in metres (perspective:
// metric scale from tag corners; 0 = the --config rig YAML's tags.object_tag_size, else arbitrary units).
struct PlanarSolveModel {
  std::string model = "auto";
  double tag_size = 0.0;
};

// The commands as functions (tests call them). Return the exit code.
int RunSolveCommand(const std::string& in, const std::string& out, bool refine, double noise_sigma, bool use_up,
                    const PlanarSolveTimeOffsets& time_offsets = {}, const PlanarSolveModel& model = {});
int RunSolveCommand(io::Observations obs, const std::string& out, bool refine, double noise_sigma, bool use_up,
                    const PlanarSolveTimeOffsets& time_offsets = {}, const PlanarSolveModel& model = {});
int RunEvalCommand(const std::string& result, const std::string& truth, const std::string& json_out);

}  // namespace rigrecon::planar
