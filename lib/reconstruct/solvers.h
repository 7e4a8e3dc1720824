// The solver seam of the reconstruction service: what the service needs from the planar solver (lib/planar,
// Angst & Pollefeys) and the reference-plane solver (lib/refplane, Rother & Carlsson). The service code only
// sees these interfaces, so tests can drive it with a fake (lib/reconstruct/testing) and the real libraries are
// plugged in through small adapters (real_solvers.cc, MakeSolvers in service.h).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/observations.h"
#include "planar/planar_pipeline.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::reconstruct {

// Planar: the pipeline of lib/planar for one window (planar::SolvePlanarWindow), in its own types.
class PlanarWindowSolver {
 public:
  virtual ~PlanarWindowSolver() = default;
  // `obs`: one frame per (window frame, camera), utime = the reference time. Points missing in some frame of
  // a camera are already removed. `options` must have passed Check(). Never throws for degenerate data:
  // returns a status (planar::PlanarResult::ok()).
  virtual planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) = 0;
};

// Reference-plane: lib/refplane's RefPlaneSolver for one window, returning lib/refplane's own result (one type,
// docs/architecture.md; the message builder in messages.cc merges its plane points into the published points).
class RefplaneWindowSolver {
 public:
  virtual ~RefplaneWindowSolver() = default;
  // `obs`: one frame per view; `reference`: the 4 reference point ids. Never throws for degenerate data:
  // returns a status (refplane::RefPlaneResult::ok()).
  virtual refplane::RefPlaneResult Solve(const io::Observations& obs, const std::vector<std::string>& reference) = 0;
};

}  // namespace rigrecon::reconstruct
