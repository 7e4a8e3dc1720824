#include "refplane/refplane_scene.h"

#include <cmath>
#include <random>

#include <Eigen/Dense>

namespace rigrecon::refplane {

Eigen::Matrix<double, 3, 4> SceneCamera::P() const {
  Eigen::Matrix<double, 3, 4> p;
  p << K * R_camera_world, -K * R_camera_world * center_world;
  return p;
}

namespace {

// Optical frame (x right, y down, z forward) looking from c at target, world z up.
}  // namespace

Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& c, const Eigen::Vector3d& target) {
  const Eigen::Vector3d f = (target - c).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(f.dot(up)) > 0.999) up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d r = f.cross(up).normalized();
  const Eigen::Vector3d d = f.cross(r);
  Eigen::Matrix3d rot;
  rot << r.transpose(), d.transpose(), f.transpose();
  return rot;
}

namespace {
Eigen::Matrix3d LookAt(const Eigen::Vector3d& c, const Eigen::Vector3d& target) { return LookAtRotation(c, target); }

void AddReference(Scene* s) {
  s->reference = {"ref:0", "ref:1", "ref:2", "ref:3"};
  const Eigen::Vector3d c[4] = {{-3, -3, 0}, {3, -3, 0}, {3, 3, 0}, {-3, 3, 0}};
  for (int k = 0; k < 4; ++k) s->points[s->reference[k]] = c[k];
}

// Observations of every point in `visible` (per view: point ids), with noise.
void Observe(Scene* s, const std::vector<std::vector<std::string>>& visible, double noise, bool noise_on_reference,
             bool with_calibration, std::mt19937_64* rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  s->noise_px = noise;
  for (size_t j = 0; j < s->cameras.size(); ++j) {
    View v;
    v.camera = "cam" + std::to_string(j);
    v.utime = static_cast<int64_t>(j) * 100000;
    const Eigen::Matrix<double, 3, 4> p = s->cameras[j].P();
    for (const std::string& id : visible[j]) {
      const Eigen::Vector3d y = p * s->points.at(id).homogeneous();
      Eigen::Vector2d x = y.head<2>() / y[2];
      const bool is_ref = id.rfind("ref:", 0) == 0;
      if (noise > 0 && (!is_ref || noise_on_reference)) x += noise * Eigen::Vector2d(g(*rng), g(*rng));
      v.points[id] = x;
    }
    if (with_calibration) {
      v.K = s->cameras[j].K;
      v.R_camera_world = s->cameras[j].R_camera_world;
    }
    s->views.push_back(std::move(v));
  }
}

}  // namespace

Scene RandomScene(const RandomSceneOptions& o) {
  Scene s;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  AddReference(&s);
  std::vector<std::string> ids;
  for (int i = 0; i < o.num_points; ++i) {
    const std::string id = "p:" + std::to_string(i);
    const double h = o.point_height_min + 0.5 * (u(rng) + 1) * (o.point_height_max - o.point_height_min);
    s.points[id] = Eigen::Vector3d(2 * u(rng), 2 * u(rng), h);
    ids.push_back(id);
  }
  Eigen::Matrix3d k;
  k << 1000, 0, 640, 0, 1000, 360, 0, 0, 1;
  for (int j = 0; j < o.num_views; ++j) {
    SceneCamera cam;
    cam.K = k;
    double az = 0, el = 0;
    if (o.visibility == Visibility::kBand) {
      az = 2 * M_PI * j / o.num_views + 0.1 * u(rng);  // a circle, so consecutive views are neighbours
      el = 0.5 + 0.1 * u(rng);
    } else {
      az = M_PI * u(rng);
      el = 0.35 + 0.5 * (u(rng) + 1) * 0.6;
    }
    const double dist = o.camera_distance * (1 + 0.2 * u(rng));
    cam.center_world = dist * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d target(0.3 * u(rng), 0.3 * u(rng), 1.0 + 0.3 * u(rng));
    cam.R_camera_world = LookAt(cam.center_world, target);
    s.cameras.push_back(cam);
  }
  std::vector<std::vector<std::string>> visible(o.num_views);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int j = 0; j < o.num_views; ++j) visible[j] = {s.reference.begin(), s.reference.end()};
  for (int i = 0; i < o.num_points; ++i) {
    for (int j = 0; j < o.num_views; ++j) {
      bool see = true;
      if (o.visibility == Visibility::kMissing) {
        see = u01(rng) >= o.missing_fraction;
      } else if (o.visibility == Visibility::kBand) {
        const int start = static_cast<int>((static_cast<int64_t>(i) * o.num_views) / o.num_points);
        const int off = ((j - start) % o.num_views + o.num_views) % o.num_views;
        see = off < o.band_width;
      }
      if (see) visible[j].push_back(ids[i]);
    }
  }
  Observe(&s, visible, o.noise_px, o.noise_on_reference, o.with_calibration, &rng);
  return s;
}

Scene PaperCubeScene(const PaperSceneOptions& o) {
  Scene s;
  std::mt19937_64 rng(o.seed);
  AddReference(&s);
  std::vector<std::string> ids;
  int k = 0;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int c = -1; c <= 1; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const std::string id = "cube:" + std::to_string(k++);
        s.points[id] = Eigen::Vector3d(a, b, o.cube_gap + 1 + c);
        ids.push_back(id);
      }
  const Eigen::Vector3d centre(0, 0, o.cube_gap + 1);
  const Eigen::Matrix3d kmat = Eigen::Vector3d(1000, 1000, 1).asDiagonal();
  constexpr int kViews = 8;
  const Eigen::Matrix3d r_tra = LookAt(Eigen::Vector3d(0, -15, 5), centre);
  for (int j = 0; j < kViews; ++j) {
    SceneCamera cam;
    cam.K = kmat;
    if (o.sequence == PaperSequence::kCircle) {
      const double az = 2 * M_PI * j / kViews;
      cam.center_world = Eigen::Vector3d(10 * std::cos(az), 10 * std::sin(az), 5);
      cam.R_camera_world = LookAt(cam.center_world, centre);
    } else {
      const double d = 20.0 - 10.0 * j / (kViews - 1);
      cam.center_world = Eigen::Vector3d(0, -d, 5);
      cam.R_camera_world = r_tra;
    }
    s.cameras.push_back(cam);
  }
  std::vector<std::vector<std::string>> visible(kViews);
  for (int j = 0; j < kViews; ++j) {
    visible[j] = {s.reference.begin(), s.reference.end()};
    visible[j].insert(visible[j].end(), ids.begin(), ids.end());
  }
  Observe(&s, visible, o.noise_px, !o.perfect_basis, o.with_calibration, &rng);
  return s;
}

Scene SceneFromGeometry(const std::map<std::string, Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& centers,
                        const Eigen::Vector3d& target, const std::vector<std::vector<std::string>>& visible,
                        double noise_px, uint64_t seed) {
  Scene s;
  std::mt19937_64 rng(seed);
  AddReference(&s);
  for (const auto& [id, x] : points) s.points[id] = x;
  Eigen::Matrix3d k;
  k << 1000, 0, 640, 0, 1000, 360, 0, 0, 1;
  std::vector<std::vector<std::string>> vis(centers.size());
  for (size_t j = 0; j < centers.size(); ++j) {
    SceneCamera cam;
    cam.K = k;
    cam.center_world = centers[j];
    cam.R_camera_world = LookAt(centers[j], target);
    s.cameras.push_back(cam);
    vis[j] = {s.reference.begin(), s.reference.end()};
    if (visible.empty()) {
      for (const auto& [id, x] : points) vis[j].push_back(id);
    } else {
      vis[j].insert(vis[j].end(), visible[j].begin(), visible[j].end());
    }
  }
  Observe(&s, vis, noise_px, true, false, &rng);
  return s;
}

double MlExpectedRms(double sigma, int m, int n) {
  return std::sqrt(2.0) * sigma * std::sqrt(std::max(0.0, 1.0 - (11.0 * m + 3.0 * n - 15.0) / (2.0 * m * n)));
}

double MlExpectedRmsExactBasis(double sigma, int m, int n) {
  return std::sqrt(2.0) * sigma * std::sqrt(std::max(0.0, 1.0 - (3.0 * m + 3.0 * n - 4.0) / (2.0 * m * n)));
}

}  // namespace rigrecon::refplane
