// Synthetic scenes with ground truth for the reference-plane solver: random scenes with full, missing and
// band-structured visibility (the paper's Sec 5.2.2 / Figs 13, 17), and the Sec 6.1 cube set-up as docs/math.md §C.3
// describes it. World frame: z up, the reference square on z = 0. Cameras perspective, pixels = K R (X - C).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

struct SceneCamera {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R_camera_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center_world = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 4> P() const;  // K R [I | -C]
};

struct Scene {
  std::vector<View> views;                         // observations (noisy if asked)
  std::array<std::string, 4> reference;            // ids "ref:0".."ref:3"
  std::map<std::string, Eigen::Vector3d> points;   // world, reference points included
  std::vector<SceneCamera> cameras;                // one per view
  double noise_px = 0;
};

enum class Visibility { kFull, kMissing, kBand };

struct RandomSceneOptions {
  int num_points = 20;
  int num_views = 6;
  Visibility visibility = Visibility::kFull;
  double missing_fraction = 0.3;   // kMissing: probability that an observation is removed
  int band_width = 5;              // kBand: consecutive views (cyclic) seeing each point
  double noise_px = 0;             // Gaussian, per coordinate
  bool noise_on_reference = true;  // false: a perfect basis
  bool with_calibration = false;   // fill View::K and View::R_camera_world (metric mode)
  double point_height_min = 0.5;   // points in [-2, 2]^2 x [min, max]
  double point_height_max = 2.5;
  double camera_distance = 12;     // cameras around the scene (random directions, upper hemisphere)
  uint64_t seed = 1;
};
Scene RandomScene(const RandomSceneOptions& options);

enum class PaperSequence { kCircle, kTranslation };  // CIR, TRA (docs/math.md §C.3)

struct PaperSceneOptions {
  PaperSequence sequence = PaperSequence::kCircle;
  double cube_gap = 1.0;           // bottom of the cube above the reference plane (units)
  double noise_px = 0;
  bool perfect_basis = false;      // no noise on the four reference points
  bool with_calibration = false;
  uint64_t seed = 1;
};
// Reference square +-3 on z = 0; cube of edge 2 (3x3x3 grid minus its centre, 26 points "cube:k");
// K = diag(1000, 1000, 1); 8 views. CIR: circle of radius 10 at height 5 looking at the cube centre;
// TRA: fixed orientation, translating horizontally at height 5 from distance 20 to 10.
Scene PaperCubeScene(const PaperSceneOptions& options);

// Optical frame (x right, y down, z forward) of a camera at `center` looking at `target`, world z up.
Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& center, const Eigen::Vector3d& target);

// A scene from given geometry: `points` (non-reference, world), camera centres looking at `target`,
// K = [1000 0 640; 0 1000 360; 0 0 1], the reference square of RandomScene; `visible[j]` lists the point ids of
// view j (empty: all points in every view); the reference points are always visible.
Scene SceneFromGeometry(const std::map<std::string, Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& centers,
                        const Eigen::Vector3d& target, const std::vector<std::vector<std::string>>& visible = {},
                        double noise_px = 0, uint64_t seed = 1);

// Expected RMS at the maximum-likelihood optimum for the cube scene (docs/math.md §C.3):
// sqrt(2) sigma sqrt(1 - (11 m + 3 n - 15) / (2 m n)).
double MlExpectedRms(double sigma, int num_views, int num_points);
// The same for the linear method's own model with an exact (noise-free) basis, RMS over the n non-reference
// points: P_j = H_j [I | -Q_j] with H_j fixed by the reference points, so the free parameters are 3m (centres) +
// 3n (points) - 4 (gauge: P, Q -> mu P + t, Q -> mu Q + t) against 2mn observations:
// sqrt(2) sigma sqrt(1 - (3m + 3n - 4) / (2mn)). First order in sigma (the linearised ML residual).
double MlExpectedRmsExactBasis(double sigma, int num_views, int num_points);

}  // namespace rigrecon::refplane
