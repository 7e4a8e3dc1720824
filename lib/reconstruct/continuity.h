// Continuity of the sliding-window solutions (docs/architecture.md §1 stage 5, docs/math.md §A.9).
//
// Each window's planar solution is defined only up to the gauge group of MATH A.9. The cameras are static, so
// the service keeps one accumulated rig estimate (cameras and their object points, in one fixed rig frame with
// axis e3) and maps every new window onto it with planar::AlignToReference / planar::ApplyGauge
// (lib/planar/planar_alignment.h, the one gauge alignment). The accumulated estimate is the running mean of
// the aligned windows, so the cameras improve as data accumulate.
//
// Then every synchronised frame's pose is estimated from the accumulated cameras and points
// (PoseFromCameras): with R(angle) s = cos(angle) (s1, s2, 0) + sin(angle) (-s2, s1, 0) + (0, 0, s3) the
// projection x = C (R s + (t, 0)) + b is linear in (cos, sin, t1, t2) (2 equations per observed point), solved
// by LS (normal equations, docs/math.md §D.3 "Poses from the accumulated cameras"), then refined by Gauss-Newton
// on (angle, t1, t2). So the published trajectory is continuous in one
// fixed rig frame, covers every synchronised frame (not only the keyframes) and needs no solver per frame.
//
// Perspective cameras (planar::PlanarCameraSolution::perspective, docs/math.md §D.3): their P is the affine
// approximation, so the above is only the start; the pose is then refined by Gauss-Newton with the perspective
// projection. MergeIntoRig averages their poses too (rotation: nearest rotation to the weighted mean; centre:
// weighted mean).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "planar/planar_alignment.h"
#include "planar/planar_solver.h"
#include "sync/frame_synchronizer.h"

namespace rigrecon::reconstruct {

// The accumulated rig estimate: static cameras and their object points, axis e3, plane basis [e1 e2].
struct RigModel {
  std::map<std::string, planar::PlanarCameraSolution> cameras;
  std::map<std::string, int> camera_weight;                  // windows merged per camera
  std::map<std::string, std::map<std::string, int>> point_weight;  // per camera, per point
  int windows_merged = 0;

  bool empty() const { return cameras.empty(); }
};

// Running mean of the aligned window's cameras and points into the model (weights capped at `max_weight` so
// the estimate keeps tracking slow changes). The first window defines the rig frame.
void MergeIntoRig(const planar::PlanarMotionSolution& aligned, RigModel* rig, int max_weight = 1000);

struct FramePose {
  int64_t utime = 0;   // µs, rig clock
  double angle = 0;    // rad
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  double rms_px = 0;   // reprojection RMS of this frame's points
  int num_points = 0;  // observations used
};

// `observations[k]` are the points seen by camera `camera_ids[k]`. Needs >= 3 observed points with known
// object coordinates (6 equations for 4 unknowns); nullopt otherwise or if the system is singular.
std::optional<FramePose> PoseFromCameras(const RigModel& rig, const std::vector<std::string>& camera_ids,
                                         const std::vector<sync::PointMap>& observations, int64_t utime);

}  // namespace rigrecon::reconstruct
