// A start for the perspective planar-motion solver that does not use the affine closed form (docs/math.md §D.3,
// "tag-pose start"): each camera's square tags give the object's pose in that camera per frame, and the relative
// poses of a static camera are conjugates of the one planar motion. Per camera, without correspondences between
// cameras:
//   * the rotation axis n_k in the camera frame: R_tag(f)^T n_k = c_tag for every frame (the axis is fixed in the
//     object), the smallest right singular vector of the stacked [R_tag(f)^T, -I] (3 rows per tag and frame);
//   * every frame's angle alpha_f about n_k from the tag's in-plane direction, up to a per-tag offset;
// then across cameras (the motion is shared): the sense of each n_k and the per-tag offsets by aligning the angle
// sequences, the shared alpha_f by their circular mean; each camera's yaw about the axis, its planar offset, the
// tag centres and the shared translation t_f by one linear least-squares fit of the tag centres'
// planar coordinates, R(-phi_k) z_f = R(alpha_f) s + t_f + q_k; finally every point (tag corner or not) is
// triangulated linearly from all frames. Exact on noise-free data. Frames: camera optical frames (x right, y down,
// z forward); the start's rig frame has z along the axis, camera 0's planar frame as its x-y axes.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "planar/perspective_solver.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

// Tag corner id "<tag>:<k>" -> (tag, k), k in 0..3 (docs/formats.md, point ids); false for any other id.
bool ParseTagCorner(const std::string& id, std::string* tag, int* corner);

// Pose of a square tag of side 2 `half` from its four corners x (normalised coordinates, cyclic order; the tag
// frame has the corners at (-1,-1), (1,-1), (1,1), (-1,1) times `half`, z = 0): the homography H ~ [r1 r2 p/half]
// of the exactly determined 8 x 9 system, scaled by the mean of |h1| and |h2|, its sign putting the tag in front,
// the rotation the nearest one to [r1 r2 r1 x r2] (docs/math.md §D.3, tag-pose start). Which corner is first and
// the order's sense change the tag frame by a fixed rotation, not the relative poses the start uses. R, p: the
// tag frame -> camera frame. False when degenerate.
bool SquarePose(const std::array<Eigen::Vector2d, 4>& x, double half, Eigen::Matrix3d* R, Eigen::Vector3d* p);

// `normalised`: the problem's tracks as undistorted normalised pinhole coordinates (x = K^-1 u with the lens
// inverted), F frames. `tag_size` > 0 gives metres (points "<tag>:<k>" are the corners of a square of that
// side, libapriltag's cyclic order); 0 works in units of the tag side. Returns false, with the reason in *why
// (naming the camera), when some camera has no complete tag (all 4 corners), or when the translations or a point
// are not determined (rank deficient, non-finite). Degenerate motion (no rotation) still gives a start: the solver
// judges the motion on its result. The start is in any gauge (ApplyPerspectiveGauge gives the output one); for
// noisy data some points may lie behind a camera (the caller's refinement rejects such a start). Robust to a share
// of frames whose tag pose is far off (docs/math.md §D.3); never throws.
bool TagPoseStart(const PlanarMotionProblem& normalised, double tag_size, PerspectivePlanarSolution* start,
                  std::string* why);

}  // namespace rigrecon::planar
