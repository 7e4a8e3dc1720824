// Scoring a reference-plane result against ground truth after the gauge alignment of docs/math.md §B.9.
//   projective: X_truth ~ H X_est, H 4x4 from the 6 2x2 minors per point (DLT, both sets normalised), points and
//               camera centres together; errors after dehomogenising, relative to the RMS spread of the truth.
//   similarity: X_truth = s R X_est + t (Umeyama; scale may be negative when rotation is fixed) - the metric gauge.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_solver.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {

struct AlignmentError {
  bool ok = false;
  Eigen::Matrix4d T_truth_est = Eigen::Matrix4d::Identity();  // homogeneous truth <- est
  double points_rel = 0;    // RMS 3-D point error / RMS spread of the truth points
  double centers_rel = 0;   // RMS centre error / RMS spread of the truth points
  double max_rel = 0;       // max over points and centres of |error| / RMS spread
  double camera_rel = 0;    // max over views of |P_truth - P_est H^-1| after unit-norm and sign (projective)
  int num_points = 0, num_centers = 0;
};

// est: homogeneous 4-vectors (W = 0 allowed: points on the reference plane in the solver frame); truth: 3-D.
// Points and centres are given separately only for the error report; both enter the fit.
AlignmentError AlignProjective(const std::vector<Eigen::Vector4d>& est_points,
                               const std::vector<Eigen::Vector3d>& truth_points,
                               const std::vector<Eigen::Vector3d>& est_centers,
                               const std::vector<Eigen::Vector3d>& truth_centers);
// Same for finite estimates, similarity gauge. allow_rotation=false: X_truth = s X_est + t (metric mode with the
// true R; s may be negative); true: Umeyama with reflection allowed through a negative scale.
AlignmentError AlignSimilarity(const std::vector<Eigen::Vector3d>& est_points,
                               const std::vector<Eigen::Vector3d>& truth_points,
                               const std::vector<Eigen::Vector3d>& est_centers,
                               const std::vector<Eigen::Vector3d>& truth_centers, bool allow_rotation);

// A finite result against its generated scene: every reconstructed point and camera centre paired with the truth,
// then AlignSimilarity.
AlignmentError AlignSimilarityToScene(const Scene& scene, const RefPlaneResult& result, bool allow_rotation);

// Camera error for the projective alignment: max over views of min_sign |P_t/|P_t| -+ P_e H^-1 / |P_e H^-1||.
double CameraErrorProjective(const std::vector<Eigen::Matrix<double, 3, 4>>& est,
                             const std::vector<Eigen::Matrix<double, 3, 4>>& truth, const Eigen::Matrix4d& T_truth_est);

}  // namespace rigrecon::refplane
