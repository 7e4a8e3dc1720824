// The solver seam of the reconstruction service: what the service needs from the planar solver (lib/planar,
// Angst & Pollefeys) and the reference-plane solver (lib/refplane, Rother & Carlsson), as plain values. The
// service code only sees these interfaces, so tests can drive it with a fake and the real libraries are
// plugged in through small adapters (real_solvers.h).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/observations.h"

namespace rigrecon::reconstruct {

// One static affine camera of a planar solution (docs/math.md §A.7-A.8).
struct PlanarCamera {
  std::string id;
  Eigen::Matrix<double, 2, 4> P = Eigen::Matrix<double, 2, 4>::Zero();  // px <- rig frame: x = P (X, 1)
  double rho = 0;                                   // px per rig unit
  std::map<std::string, Eigen::Vector3d> points;    // object frame: the points this camera tracks
};

// A planar solution in the rigrecon.planar_result/1 layout. Motion (MATH A.0):
// X_rig(f) = R(axis, angle[f]) s_object + plane_basis t[f].
struct PlanarEstimate {
  int status = 0;                  // rigrecon::planar::Status as integer, 0 = OK
  std::string status_name = "OK";
  std::string message;
  std::vector<std::string> ambiguities;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 3, 2> plane_basis = (Eigen::Matrix<double, 3, 2>() << 1, 0, 0, 1, 0, 0).finished();
  std::vector<int64_t> utimes;     // µs, one per frame
  std::vector<double> angles;      // rad
  std::vector<Eigen::Vector2d> t;  // rig units, in plane_basis
  std::vector<PlanarCamera> cameras;
  double rms_px = 0;
  double rms_closed_form_px = 0;
  std::vector<double> singular_values;
  double trig_conditioning = 0;    // MATH A.2 / C.1
  std::vector<std::string> dropped_points;
  double solve_time_ms = 0;        // wall clock

  bool ok() const { return status == 0; }
  const PlanarCamera* FindCamera(const std::string& id) const;
};

struct PlanarSolveOptions {
  bool refine = true;  // nonlinear least squares after the closed form (MATH C.1: refine by default)
  // Optional warm start for the refinement: the accumulated rig estimate (cameras with their object points,
  // axis frame) and a pose for every frame of the window (utimes/angles/t). The cameras are static, so once
  // the rig is known the window's optimum is close to it; starting there the refinement converges in a few
  // iterations even where the closed form is ill-conditioned (smooth motion, MATH C.1). Used only when the
  // closed form is not structurally degenerate, and accepted only at the noise floor.
  std::optional<PlanarEstimate> initial;
  // Wall-clock budget of the refinement(s) of one window, ms (0 = none). Live only: a deadline makes results
  // depend on the machine's speed, so replay never sets it.
  double refine_budget_ms = 0.0;
};

class PlanarSolver {
 public:
  virtual ~PlanarSolver() = default;
  // `obs`: one frame per (window frame, camera), utime = the reference time. Points missing in some frame of
  // a camera are already removed. Never throws for degenerate data: returns a status.
  virtual PlanarEstimate Solve(const io::Observations& obs, const PlanarSolveOptions& options) = 0;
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
