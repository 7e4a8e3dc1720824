// Subcommands of the batch tools (tools/solve, tools/eval pick them up through target rigrecon::refplane_cli):
//   rigrecon-solve refplane --in OBS.json --reference ID,ID,ID,ID|TAG --out RESULT.json [--metric] [--refine]
//       [--reference-size S | --reference-geometry x0,y0,..,x3,y3] [--vanishing-points VP.json] [--sigma PX]
//   rigrecon-eval  refplane --result RESULT.json --truth TRUTH.json [--alignment auto|projective|similarity]
// Callbacks throw rigrecon::InputError for bad input (exit 2) and set exit code 1 when the final status (after
// --refine when given, which runs whenever the linear result is finite and complete) is not OK or a requested
// error bound is exceeded.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace rigrecon::refplane {

void RegisterSolveCommand(CLI::App& app);
void RegisterEvalCommand(CLI::App& app);

// The two commands as functions (what the callbacks run; tests call them directly). Return the exit code.
struct SolveCommandArgs {
  std::string in, reference, out;
  bool metric = false;        // K from the observations file; R_j from the reference square (see .cc)
  double reference_size = 1;  // metric: side of the reference square in world units
  std::string reference_geometry;  // metric: "x0,y0,...,x3,y3" plane coordinates (overrides the square)
  double reference_tolerance = 2.0;   // metric: CalibrateFromReference's max_inconsistency_px
  std::string vanishing_points;    // VP.json: K and R from vanishing points (implies metric)
  bool constant_intrinsics = false;
  bool refine = false;
  std::string path = "auto";  // auto | dense | sparse
  std::string near_plane = "iterative";  // none | iterative | threshold
  bool unit_rays = false;     // the paper's weighting only (no re-weighting)
  double sigma = 0;           // RefPlaneOptions::pixel_sigma (0: from the residuals)
  double max_predicted_error = 0;  // > 0: RefPlaneOptions::max_predicted_error
};
int RunSolveCommand(const SolveCommandArgs& args);

struct EvalCommandArgs {
  std::string result, truth, json_out;
  std::string alignment = "auto";  // auto: projective for projective results, similarity for metric ones
  double max_rel = -1;             // > 0: exit 1 when the max relative error exceeds it
};
int RunEvalCommand(const EvalCommandArgs& args);

}  // namespace rigrecon::refplane
