// Top view of a planar reconstruction (rigrecon-plot): the object's trajectory and the cameras' viewing
// directions projected on the motion plane, drawn against the ground truth when given. The estimate is
// placed on the ground truth by a 2-D similarity (rotation, uniform scale, translation; a reflection when it
// fits better: the factorization cannot tell the sense of rotation, docs/math.md §A.9) fitted to the trajectory of
// the centroid of the object points both know. Also writes the reconstructed points as PLY.
#pragma once

#include <map>
#include <string>

#include <Eigen/Core>

#include "io/groundtruth.h"
#include "planar/planar_pipeline.h"

namespace rigrecon::viz {

// The estimate is a planar result (planar_pipeline.h), read with planar::ReadPlanarResult.
struct TopViewOptions {
  int size_px = 900;
  std::string title;
};

struct TopViewStats {
  double trajectory_rms = 0;      // world units, after the 2-D similarity (0 without truth)
  double trajectory_scale = 0;    // fitted scale est -> truth
  bool mirrored = false;
  int frames_compared = 0;
  // Per camera (with truth): angle between the true optical axis and the estimated affine viewing direction
  // (null vector of P's 2x3 block), after the fitted in-plane rotation. Sign and the mirror through the
  // motion plane are gauges of the affine camera (docs/math.md §A.9) and are taken as they fit best.
  std::map<std::string, double> camera_direction_error_deg;
};

// Renders the PNG; returns the fit statistics. Throws InputError if the file cannot be written.
TopViewStats RenderTopView(const planar::PlanarResult& est, const io::GroundTruth* truth, const TopViewOptions& options,
                           const std::string& png_path);

// Object points of every camera (object frame), coloured per camera, as ASCII PLY.
void WritePly(const planar::PlanarResult& est, const std::string& ply_path);

}  // namespace rigrecon::viz
