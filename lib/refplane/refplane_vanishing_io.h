// Vanishing points as an input of the metric mode (`rigrecon.vanishing_points/1`, docs/formats.md): per view the
// images of three orthogonal world directions x, y, z, given directly as homogeneous points or as the image
// lines that meet there (two or more segments per direction; the vanishing point is their least-squares
// intersection). The views are matched to the observation frames by (camera, utime).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_calibration.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

struct VanishingPointsEntry {
  std::string camera;
  int64_t utime = 0;
  VanishingPoints vp;
};

// Least-squares intersection of image lines through the segment end points (a, b) (pixels): the unit vector v
// minimising sum (l_k . v)^2 over the Hartley-normalised unit lines l_k = a_k x b_k (parallel image lines give a
// point at infinity, w = 0, which is valid).
// Throws InputError (naming `what`) for fewer than 2 segments or degenerate ones (a = b).
Eigen::Vector3d VanishingPointFromSegments(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& segments,
                                           const std::string& what);

// Throws InputError naming the file and entry for malformed input.
std::vector<VanishingPointsEntry> ParseVanishingPoints(const std::string& json_text, const std::string& what);
std::vector<VanishingPointsEntry> ReadVanishingPoints(const std::string& path);

// One VanishingPoints per view, in the order of `views`; throws InputError naming the first view without an
// entry (camera, utime).
std::vector<VanishingPoints> MatchVanishingPoints(const std::vector<View>& views,
                                                  const std::vector<VanishingPointsEntry>& entries,
                                                  const std::string& what);

}  // namespace rigrecon::refplane
