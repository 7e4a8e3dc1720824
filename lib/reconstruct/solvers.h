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

namespace rigrecon::reconstruct {

// Planar: the pipeline of lib/planar for one window (planar::SolvePlanarWindow), in its own types.
class PlanarSolver {
 public:
  virtual ~PlanarSolver() = default;
  // `obs`: one frame per (window frame, camera), utime = the reference time. Points missing in some frame of
  // a camera are already removed. `options` must have passed Check(). Never throws for degenerate data:
  // returns a status (planar::PlanarResult::ok()).
  virtual planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) = 0;
};

struct RefplaneView {
  std::string camera;
  int64_t utime = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
};

// A reference-plane solution in the rigrecon.refplane_result/1 layout.
struct RefplaneEstimate {
  int status = 0;
  std::string status_name = "OK";
  std::string message;
  std::string frame_kind = "projective";
  std::map<std::string, Eigen::Vector3d> points;
  std::vector<RefplaneView> views;
  double singular_value_ratio = 0;
  double rms_px = 0;
  std::vector<std::string> excluded_points;
  double solve_time_ms = 0;

  bool ok() const { return status == 0; }
};

class RefplaneSolver {
 public:
  virtual ~RefplaneSolver() = default;
  // `obs`: one frame per view; `reference`: the 4 reference point ids. Never throws for degenerate data.
  virtual RefplaneEstimate Solve(const io::Observations& obs, const std::vector<std::string>& reference) = 0;
};

}  // namespace rigrecon::reconstruct
