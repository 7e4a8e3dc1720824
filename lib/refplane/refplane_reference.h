// Metric mode from a reference of known geometry (Rother & Carlsson Sec 3.4 with K known, docs/math.md §B.7):
// the four reference points are a planar quadrilateral whose plane coordinates (x_k, y_k) are known in world
// units, e.g. an AprilTag (a square of known side) or any measured quadrilateral. With K_j known, the
// homography G_j (pixels <- plane coordinates, exact from the 4 points) is K_j [r1 r2 t] up to scale, which gives
// view j's pose in the reference frame (world = the reference's plane frame, z = 0 on it, z = r1 x r2).
//
// Consistency (docs/math.md §B.12): the best pose (R, t) of the declared quadrilateral for the four image
// points (homography start, then Gauss-Newton on the reprojection; 8 residuals, 6 parameters) leaves a residual
// that is 0 for exact data and ~0.7 sigma px RMS per corner for pixel noise sigma, while a geometry that differs
// from the true one by more than a similarity (a square declared for a rectangle, swapped corners) cannot be
// posed and leaves a residual of the order of the shape difference in pixels:
//     inconsistency = sqrt( sum_k |pi(K (R W_k + t)) - x_k|^2 / 4 )   (px).
// The median over the views is compared with a tolerance in px (a single grazing view does not fail the set).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

// Plane coordinates of the four reference points, in the order of the reference ids (world units).
using ReferenceGeometry = std::array<Eigen::Vector2d, 4>;

// An AprilTag of side `side`, libapriltag's corner order: (-s, s), (s, s), (s, -s), (-s, -s) with s = side / 2
// (tag frame x towards corner 1 from 0, y towards corner 0 from 3). RotationFromSquare's frame.
ReferenceGeometry SquareReference(double side);

// "x0,y0,x1,y1,x2,y2,x3,y3" (--reference-geometry). Throws InputError naming the flag.
ReferenceGeometry ParseReferenceGeometry(const std::string& text);

// World coordinates (x_k, y_k, 0) of the reference points: RefPlaneOptions::reference_world.
std::array<Eigen::Vector3d, 4> ReferenceWorldPoints(const ReferenceGeometry& geometry);

struct ReferencePose {
  bool ok = false;                      // false: degenerate corners (three collinear)
  Eigen::Matrix3d R_camera_world = Eigen::Matrix3d::Identity();  // world = the reference's plane frame
  Eigen::Vector3d center_world = Eigen::Vector3d::Zero();        // camera centre, world units
  double inconsistency = 0;             // px, see the header comment
};

// Pose of one view from the image x of the four reference points with K known: homography start (sign: the
// reference in front, t_z > 0; [r1 r2 r1 x r2] projected onto SO(3)), then the reprojection minimised.
ReferencePose PoseFromReference(const Eigen::Matrix3d& K, const std::array<Eigen::Vector2d, 4>& x,
                                const ReferenceGeometry& geometry);

struct ReferenceCalibration {
  bool ok = false;
  std::string message;                  // names the reference when the images contradict its geometry
  int views_with_pose = 0;              // views that see all four reference points (R_camera_world set)
  double median_inconsistency = 0;      // px
};

// Sets View::R_camera_world of every view with K that sees the four reference points (others keep theirs:
// the solver drops views without R in metric mode). Fails (ok = false, message naming the reference ids and the
// measured inconsistency) when the median inconsistency exceeds max_inconsistency_px or no view sees the
// reference.
ReferenceCalibration CalibrateFromReference(std::vector<View>* views, const std::array<std::string, 4>& reference,
                                            const ReferenceGeometry& geometry, double max_inconsistency_px = 2.0);

}  // namespace rigrecon::refplane
