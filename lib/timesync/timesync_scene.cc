#include "timesync/timesync_scene.h"

#include <cmath>
#include <random>

#include "common/check.h"
#include "planar/planar_scene.h"
#include "timesync/synchronise.h"

namespace rigrecon::timesync {

void SyncMotionAt(SyncMotion motion, double T, uint32_t seed, double* angle, Eigen::Vector2d* t) {
  // Phases from the seed, so scenes differ per seed; rates fixed (about 1 rad/s, 1 unit/s at most).
  const double p1 = 0.37 * (seed % 17), p2 = 0.71 * (seed % 13), p3 = 1.13 * (seed % 11);
  switch (motion) {
    case SyncMotion::kGeneric:
      // Swings back and forth (the spin rate changes sign), translation along a non-repeating curve: far from the
      // shift-invariant motions of docs/math.md §D.2.
      *angle = 1.2 * std::sin(1.1 * T + p1) + 0.5 * std::sin(2.3 * T + p2) + 0.15 * T;
      *t = Eigen::Vector2d(2.0 * std::sin(0.8 * T + p2) + 0.6 * std::cos(1.9 * T + p3),
                           1.6 * std::sin(1.2 * T + p3) + 0.5 * std::cos(2.6 * T + p1));
      return;
    case SyncMotion::kStraightLine:
      *angle = 0.4 + p1;
      *t = Eigen::Vector2d(-1.5 + 0.3 * T, 1.0 - 0.2 * T);
      return;
    case SyncMotion::kSpinAndCircle:
      *angle = 0.9 * T + p1;
      *t = 2.0 * Eigen::Vector2d(std::cos(0.37 * T + p2), std::sin(0.37 * T + p2));
      return;
  }
}

SyncSceneOptions SyncRig(const std::vector<int64_t>& clock_offsets_us, const std::vector<double>& phase_frames,
                         uint32_t seed) {
  RIGRECON_CHECK_EQ(clock_offsets_us.size(), phase_frames.size());
  SyncSceneOptions o;
  o.seed = seed;
  for (std::size_t k = 0; k < clock_offsets_us.size(); ++k) {
    SyncCameraSpec c;
    c.clock_offset_us = clock_offsets_us[k];
    c.phase_frames = phase_frames[k];
    o.cameras.push_back(c);
  }
  return o;
}

namespace {

// One camera's frames at its own exposure times: integer stamps, the exposure exactly stamp - offset (rig time
// `start` + exposure); `motion(exposure_us, &angle, &t)` gives the object's pose, `project(X)` the pixel of a
// rig-frame point. The random draws come in a fixed order (each frame's drop, then its points' noise) from the
// caller's generator and distributions, so a scene depends only on its seed.
template <class Motion, class Project>
void RenderCameraFrames(const SyncCameraSpec& spec, const std::string& id, const std::vector<std::string>& point_ids,
                        const Eigen::Matrix3Xd& points, int64_t start, double duration_s, double noise_sigma_px,
                        std::mt19937& rng, std::normal_distribution<double>& gauss,
                        std::uniform_real_distribution<double>& uni, Motion motion, Project project,
                        std::vector<io::ObservationFrame>* frames) {
  for (int f = 0;; ++f) {
    const auto exposure = static_cast<int64_t>(std::llround((f + spec.phase_frames) / spec.fps * 1e6));
    if (exposure > static_cast<int64_t>(duration_s * 1e6)) break;
    const bool drop = spec.drop_fraction > 0 && uni(rng) < spec.drop_fraction;
    double angle;
    Eigen::Vector2d t;
    motion(exposure, &angle, &t);
    io::ObservationFrame fr;
    fr.camera = id;
    fr.utime = start + exposure + spec.clock_offset_us;
    for (Eigen::Index n = 0; n < points.cols(); ++n) {
      Eigen::Vector3d X = points.col(n);
      X.head<2>() = planar::PlanarRotation(angle) * X.head<2>() + t;
      Eigen::Vector2d uv = project(X);
      if (noise_sigma_px > 0) uv += noise_sigma_px * Eigen::Vector2d(gauss(rng), gauss(rng));
      fr.points[point_ids[static_cast<std::size_t>(n)]] = uv;
    }
    if (!drop) frames->push_back(std::move(fr));
  }
}

// The truth's motion at the reference camera's stamps (exposure = stamp - its offset - start).
template <class Motion>
void TruthAtReferenceStamps(const io::Observations& obs, const std::string& reference_id, int64_t reference_offset_us,
                            int64_t start, Motion motion, planar::PlanarTrajectory* gt) {
  for (const auto& fr : obs.frames)
    if (fr.camera == reference_id) gt->utimes.push_back(fr.utime);
  const auto F = static_cast<Eigen::Index>(gt->utimes.size());
  gt->angle.resize(F);
  gt->t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    double angle;
    Eigen::Vector2d t;
    motion(gt->utimes[static_cast<std::size_t>(f)] - reference_offset_us - start, &angle, &t);
    gt->angle[f] = angle;
    gt->t.col(f) = t;
  }
}

}  // namespace

SyncScene MakeSyncScene(const SyncSceneOptions& o) {
  RIGRECON_CHECK(!o.cameras.empty());
  const int K = static_cast<int>(o.cameras.size());
  planar::PlanarSceneOptions po;
  po.num_cameras = K;
  for (const auto& c : o.cameras) po.points_per_camera.push_back(c.num_points);
  po.num_frames = 2;
  po.seed = o.seed;
  const planar::PlanarScene geometry = planar::MakePlanarScene(po);
  const int64_t start = 1'000'000;  // rig time of T = 0 (µs)
  std::mt19937 rng(o.seed * 7919u + 1u);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SyncScene scene;
  for (int k = 0; k < K; ++k) {
    const SyncCameraSpec& spec = o.cameras[static_cast<std::size_t>(k)];
    const planar::PlanarCameraSolution& cam = geometry.truth.cameras[static_cast<std::size_t>(k)];
    io::CameraInfo info;
    info.id = cam.id;
    info.width = geometry.width;
    info.height = geometry.height;
    scene.observations.cameras.push_back(info);
    scene.true_offset_us.push_back(static_cast<double>(spec.clock_offset_us - o.cameras[0].clock_offset_us));
    RenderCameraFrames(
        spec, cam.id, cam.point_ids, cam.points, start, o.duration_s, o.noise_sigma_px, rng, gauss, uni,
        [&](int64_t exposure, double* angle, Eigen::Vector2d* t) {
          SyncMotionAt(o.motion, static_cast<double>(exposure) * 1e-6, o.seed, angle, t);
        },
        [&](const Eigen::Vector3d& X) -> Eigen::Vector2d { return cam.P.leftCols<3>() * X + cam.P.col(3); },
        &scene.observations.frames);
  }
  scene.problem = ProblemFromObservations(scene.observations);
  // Truth at camera 0's stamps.
  planar::PlanarMotionSolution& gt = scene.truth;
  TruthAtReferenceStamps(
      scene.observations, geometry.truth.cameras[0].id, o.cameras[0].clock_offset_us, start,
      [&](int64_t exposure, double* angle, Eigen::Vector2d* t) {
        SyncMotionAt(o.motion, static_cast<double>(exposure) * 1e-6, o.seed, angle, t);
      },
      &gt);
  gt.cameras = geometry.truth.cameras;
  return scene;
}

}  // namespace rigrecon::timesync

namespace rigrecon::timesync {

PerspectiveSyncScene MakePerspectiveSyncScene(const PerspectiveSyncSceneOptions& o) {
  planar::PerspectiveSceneOptions go = o.geometry;
  RIGRECON_CHECK_EQ(static_cast<std::size_t>(go.num_cameras), o.cameras.size());
  go.num_frames = 1;
  go.noise_sigma_px = 0.0;
  go.seed = o.seed;
  const planar::PerspectiveScene geometry = planar::MakePerspectiveScene(go);
  const double scale = go.translation_extent * go.object_half_size / 2.6;
  const int64_t start = 1'000'000;  // rig time of T = 0 (µs)
  std::mt19937 rng(o.seed * 7919u + 3u);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  auto motion_at = [&](int64_t exposure, double* angle, Eigen::Vector2d* t) {
    SyncMotionAt(o.motion, static_cast<double>(exposure) * 1e-6, o.seed, angle, t);
    *t *= scale;
  };
  PerspectiveSyncScene scene;
  scene.intrinsics = geometry.problem.intrinsics;
  scene.tag_size = geometry.problem.tag_size;
  for (std::size_t k = 0; k < o.cameras.size(); ++k) {
    const SyncCameraSpec& spec = o.cameras[k];
    const planar::PerspectiveCameraSolution& cam = geometry.truth.cameras[k];
    const camera::CameraModel& in = scene.intrinsics[k];
    io::CameraInfo info{cam.id, in.image_size[0], in.image_size[1], Eigen::Vector4d(in.K[0], in.K[1], in.K[2], in.K[3]),
                        in.distortion};
    scene.observations.cameras.push_back(info);
    scene.true_offset_us.push_back(static_cast<double>(spec.clock_offset_us - o.cameras[0].clock_offset_us));
    RenderCameraFrames(
        spec, cam.id, cam.point_ids, cam.points, start, o.duration_s, o.noise_sigma_px, rng, gauss, uni, motion_at,
        [&](const Eigen::Vector3d& X) -> Eigen::Vector2d {
          return in.Project(cam.T_camera_rig.topLeftCorner<3, 3>() * X + cam.T_camera_rig.topRightCorner<3, 1>());
        },
        &scene.observations.frames);
  }
  scene.problem = ProblemFromObservations(scene.observations);
  planar::PerspectivePlanarSolution& gt = scene.truth;
  gt.units = "m";
  TruthAtReferenceStamps(scene.observations, geometry.truth.cameras[0].id, o.cameras[0].clock_offset_us, start,
                         motion_at, &gt);
  gt.cameras = geometry.truth.cameras;
  return scene;
}

}  // namespace rigrecon::timesync
