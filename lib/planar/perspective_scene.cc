#include "planar/perspective_scene.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "common/check.h"

namespace rigrecon::planar {
namespace {

// Lens of camera k and the focal length that makes the image half-width span half the field of view.
camera::CameraModel MakeLens(SceneLens lens, int k, double fov_deg, int width, int height, std::mt19937* rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  camera::CameraModel in;
  in.image_size = {width, height};
  SceneLens l = lens;
  if (l == SceneLens::kMixed) l = (k % 2 == 0) ? SceneLens::kRadtan : SceneLens::kEquidistant;
  switch (l) {
    case SceneLens::kPinhole:
    case SceneLens::kMixed:
      in.distortion.model = camera::DistortionModel::kNone;
      break;
    case SceneLens::kRadtan:  // barrel, monotonic over the image for fields of view up to ~100 deg
      in.distortion.model = camera::DistortionModel::kRadTan;
      in.distortion.coeffs = {-0.12 + 0.03 * uni(*rng), 0.02 + 0.005 * uni(*rng), 1e-3 * uni(*rng), 1e-3 * uni(*rng),
                   -0.002 * (1.0 + uni(*rng))};
      break;
    case SceneLens::kEquidistant:  // cv::fisheye-like coefficients
      in.distortion.model = camera::DistortionModel::kEquidistant;
      in.distortion.coeffs = {-0.01 + 0.01 * uni(*rng), 0.003 * uni(*rng), -0.001 * (1.0 + uni(*rng)), 2e-4 * uni(*rng)};
      break;
  }
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  const double xd = in.Distort(Eigen::Vector2d(std::tan(half), 0.0)).x();
  const double f = 0.5 * width / xd * (1.0 + 0.02 * uni(*rng));
  in.K = {f, f * (1.0 + 0.002 * uni(*rng)), 0.5 * width + 5.0 * uni(*rng), 0.5 * height + 5.0 * uni(*rng)};
  return in;
}

}  // namespace

void RenderPerspective(const PerspectivePlanarSolution& truth, double noise_sigma_px, uint32_t seed,
                       PerspectivePlanarProblem* problem) {
  std::mt19937 rng(seed ^ 0x5bd1e995u);
  std::normal_distribution<double> noise(0.0, 1.0);
  auto& obs = problem->observations;
  obs.utimes = truth.utimes;
  obs.cameras.resize(truth.cameras.size());
  for (std::size_t k = 0; k < truth.cameras.size(); ++k) {
    obs.cameras[k].id = truth.cameras[k].id;
    obs.cameras[k].point_ids = truth.cameras[k].point_ids;
    obs.cameras[k].W = ReprojectPerspectiveCamera(truth, problem->intrinsics[k], static_cast<int>(k));
    if (noise_sigma_px > 0.0)
      for (Eigen::Index j = 0; j < obs.cameras[k].W.cols(); ++j)
        for (Eigen::Index i = 0; i < obs.cameras[k].W.rows(); ++i) obs.cameras[k].W(i, j) += noise_sigma_px * noise(rng);
  }
}

PerspectiveScene MakePerspectiveScene(const PerspectiveSceneOptions& o) {
  RIGRECON_CHECK(o.num_cameras >= 1 && o.num_frames >= 1 && o.object_half_size > 0.0);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const int K = o.num_cameras, F = o.num_frames;
  const double h = o.object_half_size, L = o.translation_extent * h;
  PerspectiveScene scene;
  scene.width = o.width;
  scene.height = o.height;
  PerspectivePlanarSolution& gt = scene.truth;
  gt.units = "m";
  gt.angle.resize(F);
  gt.t.resize(2, F);
  const double phase = M_PI * uni(rng);
  const Eigen::Vector2d centre = 0.5 * L * Eigen::Vector2d(uni(rng), uni(rng));
  for (int f = 0; f < F; ++f) {
    gt.utimes.push_back(1'000'000 + int64_t{33'333} * f);
    const double u = F > 1 ? static_cast<double>(f) / (F - 1) : 0.0;
    double a = 0.0;
    Eigen::Vector2d t = Eigen::Vector2d::Zero();
    switch (o.motion) {
      case SceneMotion::kSmooth:
        a = 1.8 * M_PI * u + 0.6 * std::sin(2 * M_PI * 1.3 * u + phase) + phase;
        t = Eigen::Vector2d(L * std::cos(2 * M_PI * 0.9 * u + phase), L * std::sin(2 * M_PI * 1.4 * u));
        break;
      case SceneMotion::kPureTranslation:
        a = phase;
        t = Eigen::Vector2d(L * uni(rng), L * uni(rng));
        break;
      case SceneMotion::kFixedCentre:
        a = M_PI * uni(rng);
        t = centre - PlanarRotation(a) * centre;
        break;
      case SceneMotion::kSpread:
      default:
        a = M_PI * uni(rng);
        t = Eigen::Vector2d(L * uni(rng), L * uni(rng));
        break;
    }
    gt.angle[f] = std::remainder(a, 2.0 * M_PI);
    gt.t.col(f) = t;
  }

  for (int k = 0; k < K; ++k) {
    PerspectiveCameraSolution cam;
    cam.id = "cam" + std::to_string(k);
    if (o.num_tags_per_camera > 0) {
      const double s = 0.5 * o.tag_size * h;
      cam.points.resize(3, 4 * o.num_tags_per_camera);
      for (int j = 0; j < o.num_tags_per_camera; ++j) {
        const Eigen::Vector3d c = (h - s) * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(M_PI * uni(rng), Eigen::Vector3d(uni(rng), uni(rng), uni(rng)).normalized()).toRotationMatrix();
        const double corner[4][2] = {{-s, s}, {s, s}, {s, -s}, {-s, -s}};  // docs/formats.md tag frame
        for (int q = 0; q < 4; ++q) {
          cam.points.col(4 * j + q) = c + R * Eigen::Vector3d(corner[q][0], corner[q][1], 0.0);
          cam.point_ids.push_back(std::to_string(100 * (k + 1) + j) + ":" + std::to_string(q));
        }
      }
    } else {
      const int N = o.points_per_camera.empty() ? o.num_points_per_camera
                                                 : o.points_per_camera[static_cast<std::size_t>(k)];
      cam.points.resize(3, N);
      for (int n = 0; n < N; ++n) {
        cam.points.col(n) = h * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
        cam.point_ids.push_back("p" + std::to_string(100 * (k + 1) + n));
      }
    }
    // Pose: on a ring, looking at a point near the origin, rolled a little.
    const double azimuth = 2 * M_PI * k / K + 0.3 * uni(rng);
    const double elevation = (40.0 + 20.0 * uni(rng)) * M_PI / 180.0;
    const double D = o.camera_distance * h * (1.0 + 0.1 * uni(rng));
    const Eigen::Vector3d C(D * std::cos(elevation) * std::cos(azimuth), D * std::cos(elevation) * std::sin(azimuth),
                            D * std::sin(elevation));
    const Eigen::Vector3d target = 0.2 * h * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
    const Eigen::Vector3d z = (target - C).normalized();
    Eigen::Vector3d y = -(Eigen::Vector3d::UnitZ() - z.z() * z);  // image down = world down, projected
    y.normalize();
    Eigen::Matrix3d R;
    R << y.cross(z).transpose(), y.transpose(), z.transpose();
    R = Eigen::AngleAxisd(0.15 * uni(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;  // roll
    cam.T_camera_rig.setIdentity();
    cam.T_camera_rig.topLeftCorner<3, 3>() = R;
    cam.T_camera_rig.topRightCorner<3, 1>() = -R * C;
    gt.cameras.push_back(std::move(cam));
    scene.problem.intrinsics.push_back(MakeLens(o.lens, k, o.fov_deg, o.width, o.height, &rng));
  }
  scene.problem.tag_size = o.num_tags_per_camera > 0 ? o.tag_size * h : 0.0;
  RenderPerspective(gt, o.noise_sigma_px, o.seed, &scene.problem);
  scene.min_depth = MinimumDepth(gt);
  for (int k = 0; k < K; ++k) {
    const auto& in = scene.problem.intrinsics[static_cast<std::size_t>(k)];
    const Eigen::MatrixXd W = ReprojectPerspectiveCamera(gt, in, k);
    for (Eigen::Index j = 0; j + 1 < W.cols(); j += 2) {
      scene.max_image_excursion = std::max(scene.max_image_excursion, ((W.col(j).array() - in.K[2]).abs() / (0.5 * o.width)).maxCoeff());
      scene.max_image_excursion =
          std::max(scene.max_image_excursion, ((W.col(j + 1).array() - in.K[3]).abs() / (0.5 * o.height)).maxCoeff());
    }
  }
  return scene;
}

io::Observations PerspectiveSceneToObservations(const PerspectiveScene& scene) {
  io::Observations obs;
  const PlanarMotionProblem& p = scene.problem.observations;
  for (std::size_t k = 0; k < p.cameras.size(); ++k) {
    const camera::CameraModel& m = scene.problem.intrinsics[k];
    io::CameraInfo c{p.cameras[k].id, m.image_size[0], m.image_size[1],
                     Eigen::Vector4d(m.K[0], m.K[1], m.K[2], m.K[3]), m.distortion};
    obs.cameras.push_back(std::move(c));
  }
  for (std::size_t f = 0; f < p.utimes.size(); ++f)
    for (const auto& c : p.cameras) {
      io::ObservationFrame fr;
      fr.utime = p.utimes[f];
      fr.camera = c.id;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n)
        fr.points[c.point_ids[n]] = Eigen::Vector2d(c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n)),
                                                    c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n + 1)));
      obs.frames.push_back(std::move(fr));
    }
  return obs;
}

io::GroundTruth PerspectiveSceneToGroundTruth(const PerspectiveScene& scene) {
  io::GroundTruth gt;
  gt.units = "m";
  const PerspectivePlanarSolution& t = scene.truth;
  for (std::size_t k = 0; k < t.cameras.size(); ++k) {
    const camera::CameraModel& m = scene.problem.intrinsics[k];
    io::TruthCamera c;
    c.id = t.cameras[k].id;
    c.width = m.image_size[0];
    c.height = m.image_size[1];
    c.K = Eigen::Vector4d(m.K[0], m.K[1], m.K[2], m.K[3]);
    c.T_camera_world = t.cameras[k].T_camera_rig;
    c.distortion = m.distortion;
    gt.cameras.push_back(std::move(c));
    for (std::size_t n = 0; n < t.cameras[k].point_ids.size(); ++n)
      gt.object_points[t.cameras[k].point_ids[n]] = t.cameras[k].points.col(static_cast<Eigen::Index>(n));
  }
  gt.object_tag_size = scene.problem.tag_size;
  for (std::size_t f = 0; f < t.utimes.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    io::TruthObjectFrame fr;
    fr.utime = t.utimes[f];
    fr.angle = t.angle[fi];
    fr.t = t.t.col(fi);
    fr.T_world_object.topLeftCorner<2, 2>() = PlanarRotation(fr.angle);
    fr.T_world_object.block<2, 1>(0, 3) = fr.t;
    gt.object_frames.push_back(fr);
  }
  return gt;
}

}  // namespace rigrecon::planar
