// Small projective-geometry pieces of the reference-plane method: the basis homography (Eq 23, docs/math.md §B.1),
// the two residual rows of a ray (B.2), the camera calibration and rotation from three orthogonal vanishing
// points (Secs 3.3-3.4, docs/math.md §B.7) and the rotation of a camera from the image of a square with K known.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace rigrecon::refplane {

// H (3x3, pixels <- canonical basis) with H e_i ~ x_i (i = 1..3) and H (1,1,1)^T ~ x_4 (Eq 23), computed in
// Hartley-normalised image coordinates (centroid 0, mean distance sqrt(2)) and de-normalised; |H|_F = 1.
// nullopt when three of the four points are collinear: |det| of any three normalised homogeneous points
// (each scaled to unit norm) below `collinearity_tolerance`.
std::optional<Eigen::Matrix3d> BasisHomography(const std::array<Eigen::Vector2d, 4>& x,
                                               double collinearity_tolerance = 1e-6);

// Similarity T (3x3) with T x = Hartley-normalised x (centroid 0, mean distance sqrt(2)).
Eigen::Matrix3d HartleyNormalization(const std::vector<Eigen::Vector2d>& x);

// Rows [a^T; b^T] of an orthonormal basis of d^perp (|d| = 1). For any v: |rows v| = |d x v|.
Eigen::Matrix<double, 2, 3> RayComplementRows(const Eigen::Vector3d& d);

// The rotation closest to m in the Frobenius norm (SVD U diag(1, 1, det(U V^T)) V^T).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

inline Eigen::Vector2d Dehomogenize(const Eigen::Vector3d& x) { return x.head<2>() / x[2]; }

// Zero skew, square pixels: K = [f 0 u0; 0 f v0; 0 0 1] and R = R_camera_world from the images of the world
// x, y, z directions (homogeneous vanishing points, docs/math.md §B.7). The columns of R are K^-1 v_a normalised; the
// vanishing points fix them only up to sign (4 proper choices given the labels). The sign is taken from the
// signed v_a, unless `R_hint` is given: then the proper choice closest to it (Frobenius) is returned.
struct VanishingPointCalibration {
  bool ok = false;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_camera_world = Eigen::Matrix3d::Identity();
  double focal_px = 0;
};
VanishingPointCalibration CalibrateFromVanishingPoints(const Eigen::Vector3d& vx, const Eigen::Vector3d& vy,
                                                       const Eigen::Vector3d& vz,
                                                       const Eigen::Matrix3d* R_hint = nullptr);
// Same with K known (only R): columns K^-1 v_a, signs as above, projected onto SO(3).
Eigen::Matrix3d RotationFromVanishingPoints(const Eigen::Matrix3d& K, const Eigen::Vector3d& vx,
                                            const Eigen::Vector3d& vy, const Eigen::Vector3d& vz,
                                            const Eigen::Matrix3d* R_hint = nullptr);

// R_camera_square from the image of a square with corners at (-1, 1), (1, 1), (1, -1), (-1, -1) in its own
// plane z = 0 (libapriltag's corner order: tag frame x right, y down as seen in the image) and K known:
// H ~ K [r1 r2 t], sign chosen with the square in front (t_z > 0), [r1 r2 r1 x r2] projected onto SO(3).
// nullopt when the corners are degenerate.
std::optional<Eigen::Matrix3d> RotationFromSquare(const Eigen::Matrix3d& K, const std::array<Eigen::Vector2d, 4>& x);

}  // namespace rigrecon::refplane
