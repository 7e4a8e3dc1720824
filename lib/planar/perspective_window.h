// The perspective branch of the one planar pipeline (planar_pipeline.h, PlanarCameraModel::kPerspective;
// docs/math.md §D.3) and the conversions between the pipeline's layout (PlanarMotionSolution whose cameras carry
// PlanarCameraSolution::perspective) and the perspective solver's (perspective_solver.h).
#pragma once

#include <vector>

#include "camera/camera_model.h"
#include "planar/perspective_solver.h"
#include "planar/planar_pipeline.h"

namespace rigrecon::planar {

// SolvePlanarWindow for camera_model == kPerspective (see planar_pipeline.h). Never throws for any data.
PlanarResult SolvePerspectiveWindow(const PlanarMotionProblem& problem, const PlanarPipelineOptions& options);

// Pipeline layout -> solver layout (cameras in order, their intrinsics in `intrinsics`). False when a camera has no
// perspective part or the motion is incomplete. The solution must be in an axis frame (axis e3).
bool ToPerspectiveSolution(const PlanarMotionSolution& solution, PerspectivePlanarSolution* out,
                           std::vector<camera::CameraModel>* intrinsics);
// Solver layout -> pipeline layout: each camera's pose, intrinsics and affine approximation
// (PerspectiveAffineApproximation at the mean depth of its points over the frames).
PlanarMotionSolution FromPerspectiveSolution(const PerspectivePlanarSolution& solution,
                                             const std::vector<camera::CameraModel>& intrinsics);

}  // namespace rigrecon::planar
