// Shared by the perspective offset tests (docs/math.md §D.5): a table-like rig with per-camera clocks and the
// perspective solve options for its scene.
#pragma once

#include <cstdint>
#include <vector>

#include "planar/planar_pipeline.h"
#include "timesync/timesync_scene.h"

namespace rigrecon::timesync {

// Table-like: 4 cameras at 6 object half-sizes (0.9 m for a 0.3 m object), 90 deg lenses, radtan and fisheye.
inline PerspectiveSyncSceneOptions TableRig(const std::vector<int64_t>& offsets_us, const std::vector<double>& phases,
                                     uint32_t seed, double sigma = 0.0, int points = 8) {
  PerspectiveSyncSceneOptions o;
  o.geometry.num_cameras = static_cast<int>(offsets_us.size());
  o.geometry.num_points_per_camera = points;
  o.geometry.camera_distance = 6.0;
  o.geometry.fov_deg = 90.0;
  o.geometry.lens = planar::SceneLens::kMixed;
  o.seed = seed;
  o.noise_sigma_px = sigma;
  for (std::size_t k = 0; k < offsets_us.size(); ++k) {
    SyncCameraSpec c;
    c.clock_offset_us = offsets_us[k];
    c.phase_frames = phases[k];
    o.cameras.push_back(c);
  }
  return o;
}

inline planar::PlanarPipelineOptions SolveOptions(const PerspectiveSyncScene& scene) {
  planar::PlanarPipelineOptions o;
  o.camera_model = planar::PlanarCameraModel::kPerspective;
  for (std::size_t k = 0; k < scene.intrinsics.size(); ++k)
    o.intrinsics[scene.problem.cameras[k].id] = scene.intrinsics[k];
  o.tag_size = scene.tag_size;
  o.Check();
  return o;
}

}  // namespace rigrecon::timesync
