// Planar results as JSON (`rigrecon.planar_result/1`, docs/formats.md), written by `rigrecon-solve planar` and
// by the reconstruction service, read by `rigrecon-eval planar`; and the observations -> problem conversion of
// the batch tool.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "io/groundtruth.h"
#include "io/observations.h"
#include "planar/planar_refine.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

// Per camera, with --estimate-time-offsets (docs/formats.md): its clock minus the reference camera's, 1-sigma.
struct PlanarClockOffset {
  double offset_us = 0.0;
  double std_us = 0.0;
};

struct PlanarResult {
  std::string status = "OK";               // StatusName()
  std::string message;
  std::vector<std::string> ambiguities;    // AmbiguityName(), ":<camera id>" appended for per-camera entries
  PlanarMotionSolution solution;           // frames (utime, angle, t), axis, plane_basis, cameras (P, rho, points)
  double rms_px = 0.0;                     // final (refined when refined)
  double rms_closed_form_px = 0.0;
  std::vector<double> singular_values;     // of W, px
  double trig_conditioning = 0.0;
  std::vector<std::string> dropped_points; // ids dropped because missing from some frame (sorted, unique)
  double solve_time_ms = 0.0;
  std::map<std::string, PlanarClockOffset> clock_offsets;  // by camera id; empty unless offsets were estimated
};

// Result of a solve (and optional refinement). With a refinement, a closed form that failed only the final
// RMS-to-noise check (summary.has_solution) becomes OK when the refined RMS passes that check.
PlanarResult MakePlanarResult(const PlanarMotionSolution& solution, const PlanarMotionSummary& summary,
                              const PlanarRefineSummary* refine, const PlanarMotionOptions& options);

std::string PlanarResultToJson(const PlanarResult& result);
PlanarResult ParsePlanarResult(const std::string& json_text, const std::string& what = "planar result");  // throws InputError
PlanarResult ReadPlanarResult(const std::string& path);                       // throws InputError
void WritePlanarResult(const PlanarResult& result, const std::string& path);  // throws InputError

// Observations -> problem: frames matched across cameras by identical utime (only utimes every camera has are
// used); a point missing from any used frame of its camera is dropped and listed in `dropped` (as "camera/id" in
// `dropped_detail`); cameras left without points are dropped. Throws InputError for inconsistent input
// (duplicate camera/utime, no common frame, nothing left).
PlanarMotionProblem BuildPlanarProblem(const io::Observations& obs, std::vector<std::string>* dropped,
                                       std::vector<std::string>* dropped_detail = nullptr);

// Ground truth -> solution layout for scoring (cameras' P_affine, object points by id for every camera, object
// frames). Throws InputError when a camera has no P_affine.
PlanarMotionSolution TruthToSolution(const io::GroundTruth& gt);

}  // namespace rigrecon::planar
