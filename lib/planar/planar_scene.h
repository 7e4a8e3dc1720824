// Synthetic planar-motion scenes with ground truth, for tests, benchmarks and the batch tools.
// World frame: axis a = e3 (z up), plane basis V = [e1 e2]; object motion X_f = R(e3, alpha_f) s + (t_f, 0)
// (MATH A.0, docs/formats.md). Static cameras on a ring around the scene, looking at the origin from a given
// elevation (0 = viewing along the motion plane, 90 deg = top-down along the axis). Affine cameras are scaled
// orthographic; perspective cameras have focal length image_scale * distance, so both image the scene centre
// at image_scale px per unit and the affine camera is the perspective one's approximation at the centre.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "io/groundtruth.h"
#include "io/observations.h"
#include "planar/planar_solver.h"

namespace rigrecon::planar {

enum class SceneMotion {
  kSpread,             // angles uniform in [-pi, pi), translations uniform in a square: spans the 5-D subspace well
  kSmooth,             // a realistic smooth trajectory (angle swings ~2.5 rad, translation on a smooth curve)
  kPureTranslation,    // constant angle (rank 3)
  kFixedCentre,        // rotation about a fixed world point (turntable, rank 3)
  kCircle,             // driving on a circle, heading tangent (rank 3)
  kStraightLine,       // rotation while translating along one line (rank 4)
};

enum class SceneCamera { kAffine, kPerspective };

struct PlanarSceneOptions {
  int num_cameras = 3;
  std::vector<int> points_per_camera;  // empty: every camera gets num_points_per_camera
  int num_points_per_camera = 10;
  int num_frames = 60;
  SceneMotion motion = SceneMotion::kSpread;
  SceneCamera camera = SceneCamera::kAffine;
  double image_scale = 50.0;           // px per world unit at the scene centre (randomised by +-30 % per camera)
  double camera_distance = 100.0;      // world units, perspective only
  std::vector<double> elevation_deg;   // per camera; empty = uniform in [15, 60] deg
  double object_half_size = 1.5;       // points uniform in the cube [-h, h]^3 (object frame)
  double translation_extent = 3.0;     // |t| range (world units)
  double noise_sigma_px = 0.0;         // Gaussian, per coordinate
  bool shared_point_ids = false;       // every camera sees the same object points (same ids)
  uint32_t seed = 1;
};

struct PlanarScene {
  PlanarMotionProblem problem;         // noisy pixels
  PlanarMotionSolution truth;          // true motion, cameras (P = affine model / affine approximation), points
  std::vector<Eigen::Matrix4d> T_camera_world;  // per camera
  std::vector<Eigen::Vector4d> K;               // fx, fy, cx, cy (perspective)
  SceneCamera camera = SceneCamera::kAffine;
  int width = 1280, height = 720;
};

PlanarScene MakePlanarScene(const PlanarSceneOptions& options);

// Re-renders pixels of the scene's truth with the given noise (affine model) into `problem`: used by tests
// that change one thing (noise) and keep the geometry.
void RenderAffine(const PlanarMotionSolution& truth, double noise_sigma_px, uint32_t seed,
                  PlanarMotionProblem* problem);

// Files for the batch tools (docs/formats.md).
io::GroundTruth SceneToGroundTruth(const PlanarScene& scene);
io::Observations SceneToObservations(const PlanarScene& scene);

}  // namespace rigrecon::planar
