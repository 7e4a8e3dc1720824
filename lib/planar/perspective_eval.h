// Scoring of a perspective planar solution against the truth (docs/math.md §D.1 gauge): the estimate is mapped
// onto the truth by the gauge group of the perspective model -- a similarity of the plane acting on the rig
// frame (rotation about the axis, translation, scale sig), the object frame's offset (rotation, translation) and
// per camera a shift beta_k along the axis -- fitted in closed form (one circular mean for the angle offset, one
// linear least-squares problem for the rest, as docs/math.md §A.9 does for the affine model without its
// mirrors), then errors are measured in the truth's units.
#pragma once

#include <string>

#include "planar/perspective_solver.h"

namespace rigrecon::planar {

struct PerspectiveErrors {
  bool valid = false;
  std::string message;                  // why not valid
  double scale = 1.0;                   // sig: truth units per estimate unit (1 for a correct metric result)
  double angle_max_rad = 0.0, angle_rms_rad = 0.0;
  double t_rms = 0.0;                   // trajectory: RMS of the translation error (truth units)
  double t_rel = 0.0;                   // / RMS spread of the true translations
  double points_rms = 0.0;              // RMS 3-D point error (truth units)
  double points_rel = 0.0;              // / RMS spread of the true points
  double camera_orientation_max_deg = 0.0;
  double camera_position_max = 0.0;     // truth units
  double camera_position_rel_max = 0.0; // / the camera's distance to its points (mean over the window)
  int num_frames = 0, num_points = 0, num_cameras = 0;
};

// Frames matched by utime, cameras by id, points by id within the camera (a truth camera without the id looks it
// up in the other truth cameras). `fixed_scale`: do not fit the scale (scores a metric result's scale too).
PerspectiveErrors EvaluatePerspectiveSolution(const PerspectivePlanarSolution& estimate,
                                              const PerspectivePlanarSolution& truth, bool fixed_scale = false,
                                              PerspectivePlanarSolution* aligned = nullptr);

}  // namespace rigrecon::planar
