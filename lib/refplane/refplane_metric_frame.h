// The published frame of a metric reference-plane result and its plausibility (docs/math.md §B.14): after the
// refinement (which leaves the 7 similarity degrees of freedom of the metric frame free) the result is put back
// into the reference's plane frame, and an answer whose geometry cannot be the scene's is never reported as OK.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

// The similarity X_world = s R X + t (s > 0, R a rotation) that puts the four reconstructed reference points
// of a metric `result` on `reference_world` in the least-squares sense (Umeyama), applied to its points,
// plane points (directions: R only), centres, P (3x4, pixels <- world: P' = [P_left R^T | -P_left R^T C']) and
// H (= K R_camera_world: H R^T). Returns false and leaves the result unchanged when the frame is not metric, a
// reference point is missing or the four are degenerate (collinear or coincident).
bool RegaugeToReference(const std::array<Eigen::Vector3d, 4>& reference_world, RefPlaneResult* result);

// Puts the four reference points of a metric `result` exactly on `reference_world` (after RegaugeToReference they
// are their least-squares fit): the start of a refinement that holds them there (RefineOptions::fixed_points).
// False when the frame is not metric or a reference point is missing.
bool SnapToReference(const std::array<Eigen::Vector3d, 4>& reference_world, RefPlaneResult* result);

// T_camera_world (4x4: world points -> the camera's optical frame, x right, y down, z forward) of a view of a
// metric result, from P ~ K R [I | -C] with K upper triangular and positive focal lengths: R's rows by
// Gram-Schmidt from the bottom row of P's left 3x3 (sign: det > 0), t = -R C. nullopt for a projective frame or a
// singular or non-finite P.
std::optional<Eigen::Matrix4d> CameraPose(const RefPlaneResult& result, const ViewResult& view);

// T_world_reference (4x4) of a square tag from the world coordinates of its corners 0..3 (libapriltag order): the
// frame a metric solve with SquareReference publishes (refplane_t.lcm) - origin the corners' centroid, x along
// corner 0 -> 1, y along corner 3 -> 0 made orthogonal to x, z = x cross y. For scoring against a truth.
Eigen::Matrix4d SquareTagFrame(const std::array<Eigen::Vector3d, 4>& corners_world);

struct PlausibilityOptions {
  // Points and centres farther than this from the reference's centroid, in units of the reference's RMS radius
  // (half the side / sqrt(2) x 2 = side / sqrt(2) for a square: 1000 x a 15 cm tag = 106 m), are absurd.
  double max_extent = 1000;
  // A point that a view observes must be in front of it: depth (R_camera_world (X - C))_z above this fraction of
  // the point's distance from the centre (0: merely positive).
  double min_depth_fraction = 0;
};

struct Plausibility {
  bool ok = true;
  bool finite = true;   // false: a non-finite number (or a singular P), not merely an absurd geometry
  std::string message;  // names the first offending point or view
};

// For a metric result: every point, centre and P finite; points and centres within max_extent of the reference;
// every observed point (of `views`, the views the result was solved from) in front of the view. Projective
// results: finiteness only.
Plausibility CheckPlausibility(const RefPlaneResult& result, const std::vector<View>& views,
                               const std::array<Eigen::Vector3d, 4>& reference_world,
                               const PlausibilityOptions& options = {});

// Applies CheckPlausibility to an OK (or NOT_CONVERGED) result: non-finite -> NUMERICAL_FAILURE, absurd ->
// ILL_CONDITIONED, with the reason appended to the message and status_change. Returns the check.
Plausibility DemoteImplausible(const std::vector<View>& views, const std::array<Eigen::Vector3d, 4>& reference_world,
                               RefPlaneResult* result, const PlausibilityOptions& options = {});

}  // namespace rigrecon::refplane
