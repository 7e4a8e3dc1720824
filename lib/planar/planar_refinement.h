// Nonlinear refinement of a planar-motion solution (beyond the paper): minimises the reprojection error of all
// observations over the motion (alpha_f, t_f), the cameras and the object points, started from the closed form
// (planar_solver.h). Cameras are the model's scaled-orthographic affine cameras (A.7: P[:, :3] P[:, :3]^T =
// rho^2 I; parameters: rotation (angle-axis), log rho, b): a general 2x4 affine camera would make every
// camera's point heights a free scale (w^k / lambda, z * lambda), so the metric constraint is kept. Frame 0 is
// held fixed (alpha_0, t_0: part of the gauge); the rest of the gauge (MATH A.9) is left to the
// Levenberg-Marquardt damping and fixed again afterwards (centroid heights 0 per camera).
//
// Why Ceres (2.1, Debian): the problem is a bundle adjustment (independent 3-vectors per point, F frame blocks,
// K camera blocks); Ceres' Schur elimination of the points makes each iteration O(points) + a dense
// (3F + 6K)-sized reduced system, with exact autodiff Jacobians. Eigen's LevenbergMarquardt would need a dense
// Jacobian of (2 F sum N_k) x (3F + 6K + 3N) entries (60 frames x 80 points: 9600 x 660).
#pragma once

#include <string>

#include "planar/planar_solver.h"

namespace rigrecon::planar {

struct PlanarRefineOptions {
  int max_iterations = 200;            // Levenberg-Marquardt iterations, >= 1
  double function_tolerance = 1e-12;   // relative cost change that stops the solver
  double parameter_tolerance = 1e-12;
  int num_threads = 1;                 // >= 1
  double max_time_ms = 0.0;            // wall-clock budget (checked between iterations); 0 = none. A run that
                                       // hits it returns its best iterate (real-time callers; not reproducible)
  void Check() const;                  // throws InputError
};

struct PlanarRefineSummary {
  bool success = false;                // solver ran and produced a usable solution
  std::string message;                 // Ceres' termination message
  double initial_rms_px = 0.0;         // reprojection RMS before (paper §6 formula)
  double final_rms_px = 0.0;           // and after
  int iterations = 0;
  double time_ms = 0.0;
};

// Refines `solution` in place (its layout must match `problem`: same cameras, points and frames). Never throws.
bool RefinePlanarMotion(const PlanarMotionProblem& problem, const PlanarRefineOptions& options,
                        PlanarMotionSolution* solution, PlanarRefineSummary* summary);

}  // namespace rigrecon::planar
