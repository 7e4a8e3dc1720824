// Top view of a planar reconstruction (rigrecon-plot): the object's trajectory and the cameras' viewing
// directions projected on the motion plane, drawn against the ground truth when given. The estimate is
// placed on the ground truth by a 2-D similarity (rotation, uniform scale, translation; a reflection when it
// fits better: the factorization cannot tell the sense of rotation, docs/math.md §A.9) fitted to the trajectory of
// the centroid of the object points both know. Also writes the reconstructed points as PLY.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/groundtruth.h"

namespace rigrecon::viz {

// The parts of a `rigrecon.planar_result/1` file (docs/formats.md) that the plot needs.
struct PlanarTrack {
  std::string status;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 3, 2> plane_basis;
  std::vector<int64_t> utimes;
  std::vector<double> angles;
  std::vector<Eigen::Vector2d> t;
  struct Camera {
    std::string id;
    Eigen::Matrix<double, 2, 4> P;
    std::map<std::string, Eigen::Vector3d> points;  // object frame
  };
  std::vector<Camera> cameras;
};

PlanarTrack ReadPlanarTrack(const std::string& path);  // throws InputError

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
TopViewStats RenderTopView(const PlanarTrack& est, const io::GroundTruth* truth, const TopViewOptions& options,
                           const std::string& png_path);

// Object points of every camera (object frame), coloured per camera, as ASCII PLY.
void WritePly(const PlanarTrack& est, const std::string& ply_path);

}  // namespace rigrecon::viz
