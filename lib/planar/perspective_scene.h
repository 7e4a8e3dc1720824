// Synthetic planar-motion scenes with near, wide, distorted perspective cameras (docs/math.md §D.1), for the
// perspective solver's tests and benchmarks. Rig (world) frame: z up along the rotation axis, plane basis
// [e1 e2]; X_f = R(e3, alpha_f) s + (t_f, 0). Lengths in units of the object half-size h (points uniform in
// [-h, h]^3, or tag squares inside that cube). K static cameras on a ring around the origin at a given distance,
// looking at the scene centre (with jitter) from elevations in [20, 60] deg, slightly rolled; the horizontal
// field of view and the lens model are options; the focal length is chosen so that the image width spans exactly
// that field of view through the lens.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/groundtruth.h"
#include "io/observations.h"
#include "planar/perspective_solver.h"
#include "planar/planar_scene.h"

namespace rigrecon::planar {

enum class SceneLens { kPinhole, kRadtan, kEquidistant, kMixed };  // kMixed: radtan / equidistant alternately

struct PerspectiveSceneOptions {
  int num_cameras = 4;
  std::vector<int> points_per_camera;  // empty: every camera gets num_points_per_camera
  int num_points_per_camera = 10;
  int num_tags_per_camera = 0;         // > 0: points are tag corners "<tag>:<k>" (4 per tag) instead
  double tag_size = 0.5;               // in units of h (the problem's tag_size is this times object_half_size)
  int num_frames = 60;
  SceneMotion motion = SceneMotion::kSpread;  // kSpread, kSmooth, kPureTranslation, kFixedCentre
  double camera_distance = 6.0;        // from the origin, in object half-sizes (jitter +-10 %)
  double fov_deg = 90.0;               // horizontal field of view
  SceneLens lens = SceneLens::kRadtan;
  double translation_extent = 0.8;     // |t_i| <= this (half-sizes)
  double object_half_size = 0.15;      // metres: h
  int width = 640, height = 480;
  double noise_sigma_px = 0.0;
  uint32_t seed = 1;
};

struct PerspectiveScene {
  PerspectivePlanarProblem problem;    // noisy pixels, intrinsics, tag size (metres)
  PerspectivePlanarSolution truth;     // the truth (metres, rig = world frame, object frame = the object's own)
  int width = 0, height = 0;
  double max_image_excursion = 0.0;    // max over all pixels of |u - cx| / (w / 2), |v - cy| / (h / 2) (<= 1: in view)
  double min_depth = 0.0;              // smallest point depth over all cameras and frames (metres)
};

PerspectiveScene MakePerspectiveScene(const PerspectiveSceneOptions& options);

// Re-renders the truth into `problem` with the given noise (fixed seed).
void RenderPerspective(const PerspectivePlanarSolution& truth, double noise_sigma_px, uint32_t seed,
                       PerspectivePlanarProblem* problem);

// The scene as files (docs/formats.md): observations with every camera's K and lens (one frame per camera and
// utime), and the ground truth (perspective cameras, world = rig frame, the object's points and frames).
io::Observations PerspectiveSceneToObservations(const PerspectiveScene& scene);
io::GroundTruth PerspectiveSceneToGroundTruth(const PerspectiveScene& scene);

}  // namespace rigrecon::planar
