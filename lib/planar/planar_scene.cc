#include "planar/planar_scene.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "common/check.h"

namespace rigrecon::planar {
namespace {

}  // namespace

void RenderAffine(const PlanarMotionSolution& truth, double noise_sigma_px, uint32_t seed,
                  PlanarMotionProblem* problem) {
  std::mt19937 rng(seed ^ 0x9e3779b9u);
  std::normal_distribution<double> noise(0.0, 1.0);
  problem->utimes = truth.utimes;
  problem->cameras.resize(truth.cameras.size());
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    problem->cameras[k].id = truth.cameras[k].id;
    problem->cameras[k].point_ids = truth.cameras[k].point_ids;
    problem->cameras[k].W = ReprojectCamera(truth, static_cast<int>(k));
    if (noise_sigma_px > 0.0)
      for (Eigen::Index j = 0; j < problem->cameras[k].W.cols(); ++j)
        for (Eigen::Index i = 0; i < problem->cameras[k].W.rows(); ++i)
          problem->cameras[k].W(i, j) += noise_sigma_px * noise(rng);
  }
}

PlanarScene MakePlanarScene(const PlanarSceneOptions& o) {
  RIGRECON_CHECK(o.num_cameras >= 1 && o.num_frames >= 1);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int K = o.num_cameras, F = o.num_frames;
  const double pi = M_PI;
  PlanarScene scene;
  scene.camera = o.camera;
  PlanarMotionSolution& gt = scene.truth;
  gt.utimes.resize(static_cast<std::size_t>(F));
  gt.angle.resize(F);
  gt.t.resize(2, F);
  const double L = o.translation_extent;
  const Eigen::Vector2d centre(1.0, -0.5);
  const double phase = pi * uni(rng);
  const Eigen::Vector2d dir = PlanarRotation(phase) * Eigen::Vector2d::UnitX();
  for (int f = 0; f < F; ++f) {
    gt.utimes[static_cast<std::size_t>(f)] = 1'000'000 + int64_t{33'333} * f;
    const double u = F > 1 ? static_cast<double>(f) / (F - 1) : 0.0;
    double a = 0.0;
    Eigen::Vector2d t = Eigen::Vector2d::Zero();
    switch (o.motion) {
      case SceneMotion::kSpread:
        a = pi * uni(rng);
        t = Eigen::Vector2d(L * uni(rng), L * uni(rng));
        break;
      case SceneMotion::kSmooth:
        // About one lap of heading with a wobble, translation on a Lissajous curve (MATH C.1 "smooth":
        // s14/s1 of the trigonometric system ~1e-3).
        a = 1.8 * pi * u + 0.6 * std::sin(2 * pi * 1.3 * u + phase);
        t = Eigen::Vector2d(L * std::cos(2 * pi * 0.9 * u + phase), L * std::sin(2 * pi * 1.4 * u));
        break;
      case SceneMotion::kPureTranslation:
        a = 0.3;
        t = Eigen::Vector2d(L * uni(rng), L * uni(rng));
        break;
      case SceneMotion::kFixedCentre:
        a = pi * uni(rng);
        t = centre - PlanarRotation(a) * centre;
        break;
      case SceneMotion::kCircle:
        a = 2 * pi * u + phase;
        t = L * Eigen::Vector2d(std::cos(a - pi / 2), std::sin(a - pi / 2));
        break;
      case SceneMotion::kFewAngles:
        a = -1.0 + 1.1 * (f % 3);
        t = Eigen::Vector2d(L * uni(rng), L * uni(rng));
        break;
      case SceneMotion::kStraightLine:
        a = pi * uni(rng);
        t = L * uni(rng) * dir;
        break;
    }
    gt.angle[f] = a;
    gt.t.col(f) = t;
  }
  // Express the motion in the solver's gauge-free form; nothing to normalise here (truth is truth).

  // Object points.
  std::vector<Eigen::Vector3d> shared;
  const int n_shared = o.points_per_camera.empty() ? o.num_points_per_camera : o.points_per_camera[0];
  for (int n = 0; n < n_shared; ++n)
    shared.emplace_back(o.object_half_size * Eigen::Vector3d(uni(rng), uni(rng), uni(rng)));

  scene.width = 1280;
  scene.height = 720;
  const double cx = 640.0, cy = 360.0;
  gt.cameras.resize(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    PlanarCameraSolution& cam = gt.cameras[static_cast<std::size_t>(k)];
    cam.id = "cam" + std::to_string(k);
    const int N = o.points_per_camera.empty() ? o.num_points_per_camera
                                               : o.points_per_camera[static_cast<std::size_t>(k)];
    cam.points.resize(3, N);
    for (int n = 0; n < N; ++n) {
      if (o.shared_point_ids && n < static_cast<int>(shared.size())) {
        cam.points.col(n) = shared[static_cast<std::size_t>(n)];
        cam.point_ids.push_back(std::to_string(n) + ":c");
      } else {
        cam.points.col(n) = o.object_half_size * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
        cam.point_ids.push_back(std::to_string(100 * (k + 1) + n) + ":c");
      }
    }
    const double azimuth = 2 * pi * k / K + 0.4 * uni(rng);
    const double elevation = (o.elevation_deg.empty() ? 37.5 + 22.5 * uni(rng)
                                                      : o.elevation_deg[static_cast<std::size_t>(k)]) *
                             pi / 180.0;
    // Viewing direction (camera z, forward) from the camera towards the origin.
    const Eigen::Vector3d z(-std::cos(elevation) * std::cos(azimuth), -std::cos(elevation) * std::sin(azimuth),
                            -std::sin(elevation));
    Eigen::Vector3d y = -(Eigen::Vector3d::UnitZ() - z.z() * z);  // image down = world down projected
    if (y.norm() < 1e-9) y = Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0.0);
    y.normalize();
    const Eigen::Vector3d x = y.cross(z);
    Eigen::Matrix3d R_cam_world;
    R_cam_world << x.transpose(), y.transpose(), z.transpose();
    const double s = o.image_scale * (1.0 + 0.3 * uni(rng));
    const double D = o.camera_distance;
    const Eigen::Vector3d centre_world = -D * z;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R_cam_world;
    T.topRightCorner<3, 1>() = -R_cam_world * centre_world;
    scene.T_camera_world.push_back(T);
    scene.K.emplace_back(s * D, s * D, cx, cy);
    cam.P.leftCols<3>() = s * R_cam_world.topRows<2>();
    cam.P.col(3) = Eigen::Vector2d(cx, cy);
    cam.rho = s;
  }

  if (o.camera == SceneCamera::kAffine) {
    RenderAffine(gt, o.noise_sigma_px, o.seed, &scene.problem);
  } else {
    RenderAffine(gt, 0.0, o.seed, &scene.problem);  // layout
    std::mt19937 nrng(o.seed ^ 0x9e3779b9u);
    for (int k = 0; k < K; ++k) {
      const PlanarCameraSolution& cam = gt.cameras[static_cast<std::size_t>(k)];
      const Eigen::Matrix4d& T = scene.T_camera_world[static_cast<std::size_t>(k)];
      const Eigen::Vector4d& Kk = scene.K[static_cast<std::size_t>(k)];
      Eigen::MatrixXd& W = scene.problem.cameras[static_cast<std::size_t>(k)].W;
      for (int f = 0; f < F; ++f) {
        for (Eigen::Index n = 0; n < cam.points.cols(); ++n) {
          Eigen::Vector3d X = RotationAboutZ(gt.angle[f]) * cam.points.col(n);
          X.head<2>() += gt.t.col(f);
          const Eigen::Vector3d Xc = T.topLeftCorner<3, 3>() * X + T.topRightCorner<3, 1>();
          W(f, 2 * n) = Kk[0] * Xc.x() / Xc.z() + Kk[2];
          W(f, 2 * n + 1) = Kk[1] * Xc.y() / Xc.z() + Kk[3];
        }
      }
      if (o.noise_sigma_px > 0.0)
        for (Eigen::Index j = 0; j < W.cols(); ++j)
          for (Eigen::Index i = 0; i < W.rows(); ++i) W(i, j) += o.noise_sigma_px * gauss(nrng);
    }
  }
  return scene;
}

io::GroundTruth SceneToGroundTruth(const PlanarScene& scene) {
  io::GroundTruth g;
  g.units = "m";
  g.axis = Eigen::Vector3d::UnitZ();
  g.plane_basis << 1, 0, 0, 1, 0, 0;
  for (std::size_t k = 0; k < scene.truth.cameras.size(); ++k) {
    const PlanarCameraSolution& c = scene.truth.cameras[k];
    io::TruthCamera tc;
    tc.id = c.id;
    tc.model = scene.camera == SceneCamera::kAffine ? "affine" : "perspective";
    tc.width = scene.width;
    tc.height = scene.height;
    if (scene.camera == SceneCamera::kPerspective) {
      tc.K = scene.K[k];
      tc.T_camera_world = scene.T_camera_world[k];
    }
    tc.P_affine = c.P;
    g.cameras.push_back(tc);
    for (Eigen::Index n = 0; n < c.points.cols(); ++n) {
      // Object points are per camera; ids are unique per camera unless shared_point_ids (then identical).
      g.object_points[c.point_ids[static_cast<std::size_t>(n)]] = c.points.col(n);
    }
  }
  for (Eigen::Index f = 0; f < scene.truth.angle.size(); ++f) {
    io::TruthObjectFrame fr;
    fr.utime = scene.truth.utimes[static_cast<std::size_t>(f)];
    fr.angle = scene.truth.angle[f];
    fr.t = scene.truth.t.col(f);
    fr.T_world_object = Eigen::Matrix4d::Identity();
    fr.T_world_object.topLeftCorner<3, 3>() = RotationAboutZ(fr.angle);
    fr.T_world_object.block<2, 1>(0, 3) = fr.t;
    g.object_frames.push_back(fr);
  }
  return g;
}

io::Observations SceneToObservations(const PlanarScene& scene) {
  io::Observations obs;
  for (std::size_t k = 0; k < scene.problem.cameras.size(); ++k) {
    io::CameraInfo info;
    info.id = scene.problem.cameras[k].id;
    info.width = scene.width;
    info.height = scene.height;
    if (scene.camera == SceneCamera::kPerspective) info.K = scene.K[k];
    obs.cameras.push_back(info);
  }
  for (std::size_t f = 0; f < scene.problem.utimes.size(); ++f) {
    for (const auto& cam : scene.problem.cameras) {
      io::ObservationFrame fr;
      fr.utime = scene.problem.utimes[f];
      fr.camera = cam.id;
      for (std::size_t n = 0; n < cam.point_ids.size(); ++n)
        fr.points[cam.point_ids[n]] =
            Eigen::Vector2d(cam.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n)),
                            cam.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n + 1)));
      obs.frames.push_back(std::move(fr));
    }
  }
  return obs;
}

}  // namespace rigrecon::planar
