// Synthetic planar-motion rigs whose cameras expose at their own times and stamp with their own clocks, for the
// clock-offset estimator's tests, benchmark and the batch tool's end-to-end test (docs/math.md §D.2,
// docs/formats.md: camera k stamps a frame exposed at rig time T as T + clock_offset_us[k]).
// The motion is a continuous function of rig time (not a list of frames), so every camera samples the same
// motion at its own exposure times: frame rate, sub-frame phase, clock offset and dropped frames per camera.
// Geometry (cameras, points) is planar::MakePlanarScene's (affine cameras).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "io/observations.h"
#include "planar/perspective_scene.h"
#include "planar/planar_solver.h"
#include "timesync/time_offsets.h"

namespace rigrecon::timesync {

enum class SyncMotion {
  kGeneric,        // smooth, non-periodic rotation and translation (offsets observable)
  kStraightLine,   // constant-speed straight-line translation, no rotation (degenerate, §D.2)
  kSpinAndCircle,  // constant spin while the centre circles at another constant rate (rank 5, degenerate, §D.2)
};

struct SyncCameraSpec {
  int num_points = 8;
  int64_t clock_offset_us = 0;  // this camera's clock minus the rig clock
  double fps = 30.0;
  double phase_frames = 0.0;    // first exposure at rig time start + phase_frames / fps
  double drop_fraction = 0.0;   // each frame dropped with this probability
};

struct SyncSceneOptions {
  std::vector<SyncCameraSpec> cameras;
  double duration_s = 10.0;
  SyncMotion motion = SyncMotion::kGeneric;
  double noise_sigma_px = 0.0;
  uint32_t seed = 1;
};

struct SyncScene {
  io::Observations observations;      // each camera's frames stamped with its own clock
  TimeOffsetProblem problem;          // the same tracks as the estimator's input
  std::vector<double> true_offset_us; // per camera: its clock minus camera 0's
  // Truth at camera 0's exposure times (utimes = camera 0's stamps): motion, affine cameras, points.
  planar::PlanarMotionSolution truth;
};

SyncScene MakeSyncScene(const SyncSceneOptions& options);

// Options for one camera per offset (8 points, 30 fps, no drops) with the given clock offsets and phases.
SyncSceneOptions SyncRig(const std::vector<int64_t>& clock_offsets_us, const std::vector<double>& phase_frames,
                         uint32_t seed);

// The same clocks and continuous motions with perspective cameras (planar::MakePerspectiveScene's geometry: near,
// wide, distorted lenses; metres), for the perspective offset refinement (docs/math.md §D.5). The motion's
// translation is SyncMotionAt's scaled by translation_extent * object_half_size / 2.6 (its largest excursion).
struct PerspectiveSyncSceneOptions {
  planar::PerspectiveSceneOptions geometry;  // cameras, points, lenses (its motion, frames, noise unused)
  std::vector<SyncCameraSpec> cameras;       // per camera clock (size = geometry.num_cameras; num_points unused)
  double duration_s = 10.0;
  SyncMotion motion = SyncMotion::kGeneric;
  double noise_sigma_px = 0.0;
  uint32_t seed = 1;
};

struct PerspectiveSyncScene {
  io::Observations observations;            // each camera's frames on its own clock, with K and lens
  TimeOffsetProblem problem;                // the same tracks
  std::vector<camera::CameraModel> intrinsics;  // problem order
  std::vector<double> true_offset_us;       // per camera: its clock minus camera 0's
  planar::PerspectivePlanarSolution truth;  // at camera 0's stamps (utimes = camera 0's clock)
  double tag_size = 0.0;                    // m (tag-corner points) or 0
};

PerspectiveSyncScene MakePerspectiveSyncScene(const PerspectiveSyncSceneOptions& options);

// The motion at rig time T (s from the start): angle and planar translation.
void SyncMotionAt(SyncMotion motion, double T, uint32_t seed, double* angle, Eigen::Vector2d* t);

}  // namespace rigrecon::timesync
