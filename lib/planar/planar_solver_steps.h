// The steps of the closed-form planar-motion solver (planar_solver.h), one function per section of
// docs/math.md §A and of the paper (Angst & Pollefeys, ECCV 2010, §5), each with a small typed result so that it
// can be tested alone. SolvePlanarMotion runs them in this order:
//
//   NormalizeMeasurements      A.1  checks, W = [W^1 .. W^K] centred per camera, one global scale
//   FactorizeRank5             A.1  W = Mh Ah, Mh F x 5 orthonormal (subspace iteration, full SVD, or §5.1)
//   JudgeMotionRank            C.5  rank of the motion at the noise level (degenerate motions named)
//   SolveTrigonometricTransform A.2 Q_trig (Eqs 9-12): Mt = Mh Q = [c, 1-c, s, m4, m5], At = Q^-1 Ah
//   ReconstructCamerasInPlane  A.3-A.5 per-camera planar rows Pt^k, centroid gauge T (Eq 18), Pi^(k) (Eq 19)
//   RegisterCameras            A.6  Q22 (Eq 20): all cameras in one similarity frame
//   UpgradeToMetric            A.7  rho_k, w^k = P^k a; scale mean rho = 1; axis sign per camera
//   SolveFinalLinearStep       A.8  object points, b^k and the motion; gauges fixed (planar_solver.h)
//
// All work in the normalised units of NormalizeMeasurements (pixels times `scale`) until the final step, which
// returns pixels and world units. A step that fails returns the status SolvePlanarMotion reports. None throws.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "planar/planar_solver.h"

namespace rigrecon::planar {

using Matrix5d = Eigen::Matrix<double, 5, 5>;

// Status of a step: kOk, or the status (and message) the solver reports.
struct PlanarStepStatus {
  PlanarMotionStatus status = PlanarMotionStatus::kOk;
  std::string message;
  bool ok() const { return status == PlanarMotionStatus::kOk; }
};

// Where camera k's columns are in W, and its image centroid (A.1).
struct PlanarCameraColumns {
  int first_column = 0;                                // column 2n + r of W^k is W column first_column + 2n + r
  int num_points = 0;                                  // N_k
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // px, mean over frames and points, per image row
};

struct NormalizedMeasurements : PlanarStepStatus {
  Eigen::MatrixXd W;                          // F x C (C = 2 sum N_k): (pixel - camera centroid) * scale
  std::vector<PlanarCameraColumns> cameras;   // K
  double scale = 1.0;                         // 1 / RMS entry of the centred W
  int num_points = 0;                         // sum N_k
};
// kInvalidInput (shapes, non-finite pixels, no cameras), kTooFewPoints (sum N_k < 2), kTooFewFrames (F < 14),
// kNoRotation (the points do not move). Sizes are filled even when it fails.
NormalizedMeasurements NormalizeMeasurements(const PlanarMotionProblem& problem);

struct Rank5Factorization : PlanarStepStatus {
  Eigen::MatrixXd Mh;               // F x 5, orthonormal columns
  Eigen::MatrixXd Ah;               // 5 x C = Mh^T W
  Eigen::VectorXd singular_values;  // of W (normalised units), largest first (10 with subspace iteration)
  double residual2 = 0.0;           // ||W - Mh Ah||_F^2
  bool two_points = false;          // C = 4: rank 4 + the ones column (§5.1), Mh = orth([U_4, 1])
  int iterations = 0;               // subspace iterations (0 for an SVD)
};
// kNoRotation when, with two points, the constant trajectory lies in the span of the tracks.
Rank5Factorization FactorizeRank5(const Eigen::MatrixXd& W, const PlanarMotionOptions& options);

struct MotionRank : PlanarStepStatus {
  double noise_sigma = 0.0;  // normalised units: given (options.pixel_noise_sigma) or estimated from residual2
  double motion_snr = 0.0;   // s_5 / (sigma (sqrt(F) + sqrt(C))); infinite when sigma = 0
  int rank = 0;              // 5 = full
};
// kNoRotation, kRotationWithoutFreeTranslation, kStraightLineTranslation when rank < 5 (docs/math.md §C.5).
MotionRank JudgeMotionRank(const NormalizedMeasurements& data, const Rank5Factorization& factorization,
                           const PlanarMotionOptions& options);

struct TrigonometricTransform : PlanarStepStatus {
  Matrix5d Q = Matrix5d::Identity();  // Q_trig = [q1, q2, q3, q4, q5]
  Eigen::MatrixXd Mt;                 // F x 5 = Mh Q: rows (cos alpha_f, 1 - cos alpha_f, sin alpha_f, m4, m5)
  Eigen::MatrixXd At;                 // 5 x C = Q^-1 Ah
  std::vector<double> trig_sv;        // 3 smallest singular values of the F x 15 system / largest
  double trig_ratio = 0.0;            // s_15 / s_14
  double trig_conditioning = 0.0;     // s_14 / s_1
  bool searched = false;              // the rank-3 search of options.trig_search_ratio was used
};
// Gauges alpha_1 = 0 and net rotation >= 0 are fixed here. kTrigIllConditioned (no 1-D null space),
// kNumericalFailure (X not positive of rank 2, Q singular).
TrigonometricTransform SolveTrigonometricTransform(const Eigen::MatrixXd& Mh, const Eigen::MatrixXd& Ah,
                                                   const PlanarMotionOptions& options);

struct CameraInPlane {
  Eigen::Matrix2d Pt = Eigen::Matrix2d::Zero();      // [pt_1 pt_2] (A.3), averaged over the camera's points
  double pt_conditioning = 0.0;                      // s_min / s_max of Pt
  bool has_T = false;                                // Pt invertible: lends the centroid gauge
  Eigen::Matrix2d T = Eigen::Matrix2d::Zero();       // A.5 step 1 (Eq 18, own centroid gauge)
  Eigen::Matrix2d Pi_own = Eigen::Matrix2d::Zero();  // Pi^(k) in the camera's own planar frame (Eq 19)
};
struct PlanarCameras : PlanarStepStatus {
  std::vector<CameraInPlane> cameras;  // K
};
// kAllCamerasInMotionPlane (no camera with invertible Pt), kNumericalFailure. Camera ids only for messages.
PlanarCameras ReconstructCamerasInPlane(const Eigen::MatrixXd& At, const std::vector<PlanarCameraColumns>& columns,
                                        const PlanarMotionProblem& problem, const PlanarMotionOptions& options);

struct CameraRegistration : PlanarStepStatus {
  Eigen::Matrix2d Q22 = Eigen::Matrix2d::Identity();  // common frame: Pi^k ~ Q22 Pt^k (up to a similarity)
};
// kNumericalFailure when G = Q22^T Q22 is not positive definite.
CameraRegistration RegisterCameras(const std::vector<CameraInPlane>& cameras);

struct MetricCamera {
  Eigen::Matrix2d Pi = Eigen::Matrix2d::Zero();  // Q22 Pt^k / mean rho: P^k[:, :2]^T
  Eigen::Vector2d w = Eigen::Vector2d::Zero();   // P^k a (sign: axis up in the image)
  double rho = 0.0;                              // P[:, :3] P[:, :3]^T = rho^2 I, mean over cameras 1
  bool heights_observable = true;                // |w| >= options.min_axis_visibility rho
};
struct MetricUpgrade : PlanarStepStatus {
  Eigen::Matrix2d Q22 = Eigen::Matrix2d::Identity();  // registration scaled by 1 / mean rho
  std::vector<MetricCamera> cameras;                   // K
};
// kNumericalFailure on a zero camera scale.
MetricUpgrade UpgradeToMetric(const CameraRegistration& registration, const std::vector<CameraInPlane>& cameras,
                              const PlanarMotionOptions& options);

// Writes the complete solution (pixels, world units; gauges of planar_solver.h). kNumericalFailure when the
// block system is singular.
PlanarStepStatus SolveFinalLinearStep(const PlanarMotionProblem& problem, const NormalizedMeasurements& data,
                                      const TrigonometricTransform& trig, const MetricUpgrade& metric,
                                      PlanarMotionSolution* solution);

}  // namespace rigrecon::planar
