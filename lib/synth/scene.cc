#include "synth/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "common/check.h"
#include "synth/random.h"
#include "synth/tag_family.h"

namespace rigrecon::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Tag frame from its outward face normal and its "down" direction (tag y), both in the parent frame.
Eigen::Isometry3d TagFrame(const Eigen::Vector3d& origin, const Eigen::Vector3d& outward_normal,
                           const Eigen::Vector3d& down) {
  const Eigen::Vector3d z = -outward_normal.normalized();
  const Eigen::Vector3d y = down.normalized();
  const Eigen::Vector3d x = y.cross(z);  // right-handed: x = y x z
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = origin;
  return T;
}

// Slab test: does the segment p0 + s (p1 - p0), s in [0, s_max], meet the axis-aligned box [lo, hi]?
bool SegmentHitsBox(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi, double s_max) {
  double s0 = 0, s1 = s_max;
  const Eigen::Vector3d d = p1 - p0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (p0[i] < lo[i] || p0[i] > hi[i]) return false;
      continue;
    }
    double a = (lo[i] - p0[i]) / d[i], b = (hi[i] - p0[i]) / d[i];
    if (a > b) std::swap(a, b);
    s0 = std::max(s0, a);
    s1 = std::min(s1, b);
    if (s0 > s1) return false;
  }
  return true;
}

// The per-camera lens options (scene.h): sizes, ranges, and each distortion model valid out to the image edge.
void CheckLenses(const SynthOptions& o) {
  auto fail = [](const std::string& m) { throw InputError("synth options: " + m); };
  const auto per_camera = [&](size_t n, const char* what) {
    if (n != 0 && static_cast<int>(n) != o.num_cameras) {
      fail(std::string(what) + ": give one per camera (" + std::to_string(o.num_cameras) + ") or none");
    }
  };
  per_camera(o.camera_distances.size(), "camera distances");
  per_camera(o.hfov_deg.size(), "fields of view");
  per_camera(o.distortions.size(), "distortions");
  for (double d : o.camera_distances) {
    if (!(d > 0)) fail("camera distances must be > 0");
  }
  for (double f : o.hfov_deg) {
    if (!(f >= 10 && f <= 150)) fail("fields of view must be in [10, 150] deg");
  }
  for (size_t k = 0; k < o.distortions.size(); ++k) {
    camera::CameraModel m;
    m.distortion = o.distortions[k];
    const std::string problem = m.Validate();
    if (!problem.empty()) fail("camera " + std::to_string(k) + ": " + problem);
    if (!o.hfov_deg.empty() && !(std::tan(0.5 * o.hfov_deg[k] * kPi / 180) < 0.95 * m.MaxValidRadius())) {
      fail("camera " + std::to_string(k) + ": the lens model folds back inside the field of view");
    }
  }
}

// Distorted normalised radius of an undistorted radius r along the x axis (no tangential part there for the
// radial models; radtan's p2 term adds 3 p2 r² along x, included).
double DistortedRadius(const camera::Distortion& d, double r) {
  const double xy[2] = {r, 0};
  double xy_d[2];
  camera::Distort(d.model, d.coeffs.data(), static_cast<int>(d.coeffs.size()), xy, xy_d);
  return xy_d[0];
}

// "table" (scene.h PresetOptions): 4 cameras 1.2-2.5 m from a 30 cm box with 20 cm tags on a table, 70-100°
// lenses, visible barrel distortion (OpenCV radtan, k1 around -0.3), cam2 an equidistant fisheye (the nearest
// camera, so that its wide lens still sees the tags large enough to detect), 30 fps.
SynthOptions TablePreset() {
  SynthOptions o;
  o.fps = 30;
  o.duration_s = 10;
  o.camera_distances = {1.7, 2.1, 1.2, 2.5};
  o.hfov_deg = {95, 80, 100, 70};
  o.distortions = {
      {camera::DistortionModel::kRadTan, {-0.30, 0.09, 4e-4, -3e-4, -0.012}},
      {camera::DistortionModel::kRadTan, {-0.28, 0.08, -5e-4, 6e-4}},
      {camera::DistortionModel::kEquidistant, {-0.012, 0.04, -0.05, 0.02}},
      {camera::DistortionModel::kRadTan, {-0.26, 0.07, 2e-4, 1e-4, -0.008}},
  };
  o.elevation_min_deg = 30;
  o.elevation_max_deg = 50;
  o.box_size = 0.3;
  o.box_height = 0.25;
  o.object_tag_size = 0.2;
  o.world_tag_size = 0.15;
  o.num_world_tags = 3;
  o.amplitude_x = 0.3;
  o.amplitude_y = 0.2;
  o.angle_amplitude = 1.3;
  o.motion_period_s = 4;
  return o;
}
}  // namespace

MotionType ParseMotionType(const std::string& name) {
  if (name == "lissajous") return MotionType::kLissajous;
  if (name == "circle") return MotionType::kCircle;
  if (name == "turntable") return MotionType::kTurntable;
  if (name == "translation") return MotionType::kTranslation;
  if (name == "line") return MotionType::kLine;
  throw InputError("unknown motion type '" + name + "' (lissajous, circle, turntable, translation, line)");
}

std::string MotionTypeName(MotionType type) {
  switch (type) {
    case MotionType::kLissajous: return "lissajous";
    case MotionType::kCircle: return "circle";
    case MotionType::kTurntable: return "turntable";
    case MotionType::kTranslation: return "translation";
    case MotionType::kLine: return "line";
  }
  return "?";
}

int SynthOptions::NumFrames() const { return static_cast<int>(std::lround(duration_s * fps)); }

void SynthOptions::Check() const {
  auto fail = [](const std::string& m) { throw InputError("synth options: " + m); };
  if (width < 64 || height < 64 || width > 8192 || height > 8192) fail("image size must be within 64..8192 px");
  if (!(fps > 0 && fps <= 1000)) fail("fps must be in (0, 1000]");
  if (!(duration_s > 0) || NumFrames() < 1) fail("duration must give at least one frame");
  if (NumFrames() > 1'000'000) fail("too many frames");
  if (!(exposure_phase_jitter >= 0 && exposure_phase_jitter <= 1)) fail("exposure phase jitter must be in [0, 1]");
  if (supersample < 1 || supersample > 8) fail("supersample must be in 1..8");
  if (!(blur_sigma_px >= 0 && blur_sigma_px <= 20)) fail("blur sigma must be in [0, 20] px");
  if (!(image_noise_sigma >= 0 && image_noise_sigma <= 100)) fail("image noise sigma must be in [0, 100]");
  if (!(observation_noise_px >= 0 && observation_noise_px <= 100)) fail("observation noise must be in [0, 100] px");
  if (!(drop_probability >= 0 && drop_probability < 1)) fail("drop probability must be in [0, 1)");
  if (num_cameras < 1 || num_cameras > 64) fail("number of cameras must be in 1..64");
  if (!clock_offsets_us.empty() && static_cast<int>(clock_offsets_us.size()) != num_cameras) {
    fail("clock offsets: give one per camera (" + std::to_string(num_cameras) + ")");
  }
  if (random_clock_offset_us < 0) fail("random clock offset must be >= 0");
  if (!(camera_distance > 0)) fail("camera distance must be > 0");
  if (!(elevation_min_deg >= 1 && elevation_max_deg <= 89 && elevation_min_deg <= elevation_max_deg)) {
    fail("elevations must satisfy 1 <= min <= max <= 89 deg");
  }
  if (!(roll_max_deg >= 0 && roll_max_deg <= 45)) fail("roll must be in [0, 45] deg");
  if (!(focal_px >= 0)) fail("focal length must be >= 0 (0 = auto)");
  if (!(fill > 0 && fill <= 1)) fail("fill must be in (0, 1]");
  CheckLenses(*this);
  if (!(box_size > 0 && box_height > 0)) fail("box size and height must be > 0");
  if (!(object_tag_size > 0 && world_tag_size > 0)) fail("tag sizes must be > 0");
  if (object_tag_size > std::min(box_size, box_height)) fail("object tags must fit on the box faces");
  if (num_world_tags < 0 || num_world_tags > 50) fail("number of world tags must be in 0..50");
  if (!(world_tag_radius >= 0)) fail("world tag radius must be >= 0");
  if (!(amplitude_x >= 0 && amplitude_y >= 0 && angle_amplitude >= 0)) fail("motion amplitudes must be >= 0");
  if (!(motion_period_s > 0)) fail("motion period must be > 0");
  if (video != "none" && video != "avi" && video != "mkv") fail("video must be none, avi or mkv");
  if (png_compression < 0 || png_compression > 9) fail("PNG compression must be in 0..9");
  if (threads < 1 || threads > 64) fail("threads must be in 1..64");
  // Tag ids: distinct and within the family.
  const TagFamily fam(family);
  std::vector<int> ids;
  for (int i = 0; i < 5; ++i) ids.push_back(first_object_tag_id + i);
  if (reference_tag) ids.push_back(reference_tag_id);
  for (int i = 0; i < num_world_tags; ++i) ids.push_back(first_world_tag_id + i);
  for (int id : ids) {
    if (id < 0 || id >= fam.num_codes()) fail("tag id " + std::to_string(id) + " not in " + family);
  }
  std::sort(ids.begin(), ids.end());
  if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) fail("tag ids of the object, reference and world tags overlap");
}


SynthOptions PresetOptions(const std::string& name) {
  SynthOptions o;
  if (name == "default") return o;
  if (name == "small") {
    o.fps = 10;
    o.duration_s = 4;
    o.motion_period_s = 3;
    o.num_world_tags = 2;
    return o;
  }
  if (name == "wide") {
    o.camera_distance = 2.5;
    o.fps = 10;
    o.duration_s = 6;
    o.motion_period_s = 4;
    return o;
  }
  if (name == "table") return TablePreset();
  throw InputError("unknown preset '" + name + "' (default, small, wide, table)");
}

std::vector<std::string> PresetNames() { return {"default", "small", "wide", "table"}; }

// ---------------------------------------------------------------------------------------------- cameras

Eigen::Vector3d SynthCamera::Center() const { return T_camera_world.inverse().translation(); }

void SynthCamera::SetDistortion(const camera::Distortion& d) {
  distortion = d;
  max_valid_radius = InternalModel().MaxValidRadius();
}

camera::CameraModel SynthCamera::InternalModel() const {
  camera::CameraModel m;
  m.image_size = {width, height};
  m.K = {K[0], K[1], K[2], K[3]};
  m.distortion = distortion;
  return m;
}

camera::CameraModel SynthCamera::FileModel() const {
  camera::CameraModel m = InternalModel();
  m.K[2] += kApriltagPixelOffset;
  m.K[3] += kApriltagPixelOffset;
  return m;
}

bool SynthCamera::Project(const Eigen::Vector3d& p, Eigen::Vector2d* uv) const {
  if (!(p.z() > 1e-9)) return false;
  if (distortion.model == camera::DistortionModel::kNone) {
    *uv = Eigen::Vector2d(K[0] * p.x() / p.z() + K[2], K[1] * p.y() / p.z() + K[3]);
    return true;
  }
  const double xy[2] = {p.x() / p.z(), p.y() / p.z()};
  if (!(xy[0] * xy[0] + xy[1] * xy[1] < max_valid_radius * max_valid_radius)) return false;
  double xy_d[2];
  camera::Distort(distortion.model, distortion.coeffs.data(), static_cast<int>(distortion.coeffs.size()), xy, xy_d);
  *uv = Eigen::Vector2d(K[0] * xy_d[0] + K[2], K[1] * xy_d[1] + K[3]);
  return true;
}

bool SynthCamera::ProjectWorld(const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) const {
  return Project(T_camera_world * p_world, uv);
}

bool SynthCamera::InImage(const Eigen::Vector2d& uv, double m) const {
  return uv.x() >= m && uv.y() >= m && uv.x() <= width - 1 - m && uv.y() <= height - 1 - m;
}

// ------------------------------------------------------------------------------------------------- tags

Eigen::Vector3d SynthTag::PointInTag(int k) const {
  const double s = size / 2;
  switch (k) {
    case 0: return {-s, s, 0};
    case 1: return {s, s, 0};
    case 2: return {s, -s, 0};
    case 3: return {-s, -s, 0};
    default: return {0, 0, 0};
  }
}

Eigen::Vector3d SynthTag::FaceNormalInParent() const { return -T_parent_tag.linear().col(2); }

std::string PointId(int tag_id, int k) {
  return std::to_string(tag_id) + ":" + (k == 4 ? std::string("c") : std::to_string(k));
}

Eigen::Isometry3d ObjectPose::T_world_object() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.x(), t.y(), 0);
  return T;
}

// ------------------------------------------------------------------------------------------------ scene

ObjectPose Scene::PoseAt(int64_t utime) const {
  const SynthOptions& o = options;
  const double tau = static_cast<double>(utime - o.start_utime) * 1e-6;
  const double w = 2 * kPi / o.motion_period_s;
  const double* ph = motion_phase;
  // Incommensurate fractions of the base period, so that cos(angle), sin(angle), t1, t2 and 1 stay linearly
  // independent over any window longer than about a third of the period (docs/math.md §A.10, C.1).
  const Eigen::Vector2d lissajous(o.amplitude_x * std::sin(w * tau + ph[0]),
                                  o.amplitude_y * std::sin(w / 0.63 * tau + ph[1]));
  const double sweep = o.angle_amplitude * (0.75 * std::sin(w / 0.71 * tau + ph[2]) +
                                            0.25 * std::sin(w / 0.29 * tau + ph[3]));
  ObjectPose pose;
  pose.utime = utime;
  switch (o.motion) {
    case MotionType::kLissajous:
      pose.t = lissajous;
      pose.angle = sweep;
      break;
    case MotionType::kCircle: {  // heading tangent to a circle of radius amplitude_x: a fixed rotation centre
      const double a = w * tau + ph[0];
      pose.t = o.amplitude_x * Eigen::Vector2d(std::cos(a), std::sin(a));
      pose.angle = a + kPi / 2;
      break;
    }
    case MotionType::kTurntable:
      pose.t = Eigen::Vector2d::Zero();
      pose.angle = sweep;
      break;
    case MotionType::kTranslation:
      pose.t = lissajous;
      pose.angle = ph[4];
      break;
    case MotionType::kLine:
      pose.t = o.amplitude_x * std::sin(w * tau + ph[0]) *
               Eigen::Vector2d(std::cos(line_direction), std::sin(line_direction));
      pose.angle = sweep;
      break;
  }
  return pose;
}

int64_t Scene::ExposureUtime(int cam, int frame) const {
  return options.start_utime + cameras[cam].phase_us + std::llround(frame * 1e6 / options.fps);
}

double Scene::GroundGrey(double x, double y) const {
  double g = 128;
  for (const auto& wv : ground_wave) g += wv[3] * std::sin(wv[0] * x + wv[1] * y + wv[2]);
  return std::clamp(g, 30.0, 225.0);
}

bool Scene::OccludedByBox(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& p_world,
                          const Eigen::Isometry3d& T_world_object) const {
  const Eigen::Isometry3d T_object_world = T_world_object.inverse();
  const double a = options.box_size / 2;
  return SegmentHitsBox(T_object_world * camera_center, T_object_world * p_world, Eigen::Vector3d(-a, -a, 0),
                        Eigen::Vector3d(a, a, options.box_height), 1 - 1e-9);
}

Scene BuildScene(const SynthOptions& options) {
  options.Check();
  Scene scene;
  scene.options = options;
  const SynthOptions& o = options;
  {
    const TagFamily fam(o.family);
    scene.tag_total_width = fam.total_width();
    scene.tag_border_width = fam.width_at_border();
  }
  Random rng(o.seed, /*stream=*/1);
  for (double& p : scene.motion_phase) p = rng.Uniform(0, 2 * kPi);
  scene.line_direction = rng.Uniform(0, kPi);
  for (auto& wv : scene.ground_wave) {
    const double wavelength = std::exp(rng.Uniform(std::log(0.05), std::log(0.8)));  // m
    const double dir = rng.Uniform(0, 2 * kPi);
    wv[0] = 2 * kPi / wavelength * std::cos(dir);
    wv[1] = 2 * kPi / wavelength * std::sin(dir);
    wv[2] = rng.Uniform(0, 2 * kPi);
    wv[3] = rng.Uniform(6, 14);
  }

  // Box tags: sides (outward normals +x, +y, -x, -y of the object frame) upright, then the top.
  const double a = o.box_size / 2, h = o.box_height;
  const Eigen::Vector3d normals[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitX(),
                                      -Eigen::Vector3d::UnitY()};
  for (int i = 0; i < 4; ++i) {
    SynthTag tag;
    tag.id = o.first_object_tag_id + i;
    tag.size = o.object_tag_size;
    tag.on_object = true;
    tag.T_parent_tag = TagFrame(a * normals[i] + Eigen::Vector3d(0, 0, h / 2), normals[i], -Eigen::Vector3d::UnitZ());
    tag.face_min = Eigen::Vector2d(-a, -h / 2);
    tag.face_max = Eigen::Vector2d(a, h / 2);
    tag.shade = 0.8 + 0.05 * i;
    scene.object_tags.push_back(tag);
  }
  {
    SynthTag top;
    top.id = o.first_object_tag_id + 4;
    top.size = o.object_tag_size;
    top.on_object = true;
    top.T_parent_tag = TagFrame(Eigen::Vector3d(0, 0, h), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitX());
    top.face_min = Eigen::Vector2d(-a, -a);
    top.face_max = Eigen::Vector2d(a, a);
    scene.object_tags.push_back(top);
  }

  // Ground tags on an ellipse just outside the box's range, each turned by a random yaw.
  const double bit = o.world_tag_size / scene.tag_border_width;
  const double ring = bit * scene.tag_total_width / 2;  // half width of the tag incl. its white ring
  const double reach = a * std::sqrt(2.0) + 1.5 * ring;
  const double rx = o.world_tag_radius > 0 ? o.world_tag_radius : o.amplitude_x + reach;
  const double ry = o.world_tag_radius > 0 ? o.world_tag_radius : std::max(o.amplitude_y, 0.6 * o.amplitude_x) + reach;
  const int n_ground = (o.reference_tag ? 1 : 0) + o.num_world_tags;
  const double theta0 = kPi + rng.Uniform(-0.3, 0.3);
  for (int j = 0; j < n_ground; ++j) {
    SynthTag tag;
    tag.id = (o.reference_tag && j == 0) ? o.reference_tag_id : o.first_world_tag_id + j - (o.reference_tag ? 1 : 0);
    tag.size = o.world_tag_size;
    const double th = theta0 + 2 * kPi * j / n_ground;
    const double yaw = rng.Uniform(0, 2 * kPi);
    tag.T_parent_tag = TagFrame(Eigen::Vector3d(rx * std::cos(th), ry * std::sin(th), 0), Eigen::Vector3d::UnitZ(),
                                Eigen::Vector3d(-std::cos(yaw), -std::sin(yaw), 0));
    tag.face_min = Eigen::Vector2d(-ring, -ring);
    tag.face_max = Eigen::Vector2d(ring, ring);
    scene.world_tags.push_back(tag);
  }

  // Bounding points of the scene: box vertices along the trajectory, ground tag rings.
  std::vector<Eigen::Vector3d> bound;
  const int n = o.NumFrames();
  const int samples = std::min(n, 400);
  for (int i = 0; i < samples; ++i) {
    const int64_t ut = o.start_utime + std::llround((samples > 1 ? i * (n - 1.0) / (samples - 1) : 0) * 1e6 / o.fps);
    const Eigen::Isometry3d T = scene.PoseAt(ut).T_world_object();
    for (int v = 0; v < 8; ++v) {
      bound.push_back(T * Eigen::Vector3d((v & 1) ? a : -a, (v & 2) ? a : -a, (v & 4) ? h : 0));
    }
  }
  for (const auto& tag : scene.world_tags) {
    for (int v = 0; v < 4; ++v) {
      bound.push_back(tag.T_parent_tag * Eigen::Vector3d((v & 1) ? ring : -ring, (v & 2) ? ring : -ring, 0));
    }
  }

  // Cameras.
  const Eigen::Vector3d target(0, 0, h / 2);
  const double az0 = rng.Uniform(0, 2 * kPi);
  Random offsets_rng(o.seed, /*stream=*/2);
  for (int k = 0; k < o.num_cameras; ++k) {
    SynthCamera cam;
    cam.id = "cam" + std::to_string(k);
    cam.width = o.width;
    cam.height = o.height;
    const double az = az0 + 2 * kPi * k / o.num_cameras + rng.Uniform(-0.25, 0.25) * 2 * kPi / o.num_cameras;
    const double el = rng.Uniform(o.elevation_min_deg, o.elevation_max_deg) * kPi / 180;
    double dist = o.camera_distance * rng.Uniform(0.95, 1.05);
    if (!o.camera_distances.empty()) dist = o.camera_distances[k];
    const double roll = rng.Uniform(-o.roll_max_deg, o.roll_max_deg) * kPi / 180;
    const Eigen::Vector3d look = target + Eigen::Vector3d(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05), 0);
    const Eigen::Vector3d center =
        look + dist * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d zc = (look - center).normalized();
    const Eigen::Vector3d xc = zc.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d yc = zc.cross(xc);
    Eigen::Matrix3d R_camera_world;
    R_camera_world.row(0) = xc;
    R_camera_world.row(1) = yc;
    R_camera_world.row(2) = zc;
    R_camera_world = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_camera_world;
    cam.T_camera_world = Eigen::Isometry3d::Identity();
    cam.T_camera_world.linear() = R_camera_world;
    cam.T_camera_world.translation() = -R_camera_world * center;
    const double cx = (o.width - 1) / 2.0, cy = (o.height - 1) / 2.0;
    double f = o.focal_px;
    const camera::Distortion lens = o.distortions.empty() ? camera::Distortion{} : o.distortions[k];
    if (!o.hfov_deg.empty()) {
      // The ray hfov/2 off axis images at the middle of the left/right edge: (w/2) = f * distorted radius.
      f = 0.5 * o.width / DistortedRadius(lens, std::tan(0.5 * o.hfov_deg[k] * kPi / 180));
    } else if (f <= 0) {
      double worst = 0;  // largest |X/Z| / half width (or |Y/Z| / half height) over the bounding points
      for (const auto& p : bound) {
        const Eigen::Vector3d pc = cam.T_camera_world * p;
        RIGRECON_CHECK(pc.z() > 0) << "scene point behind camera " << cam.id << " (camera too close)";
        worst = std::max({worst, std::abs(pc.x() / pc.z()) / (o.fill * cx), std::abs(pc.y() / pc.z()) / (o.fill * cy)});
      }
      f = 1 / worst;
    }
    cam.K = Eigen::Vector4d(f, f, cx, cy);
    cam.SetDistortion(lens);
    if (!o.clock_offsets_us.empty()) {
      cam.clock_offset_us = o.clock_offsets_us[k];
    } else if (o.random_clock_offset_us > 0) {
      cam.clock_offset_us = offsets_rng.UniformInt(-o.random_clock_offset_us, o.random_clock_offset_us);
    }
    cam.phase_us = std::llround(offsets_rng.Uniform(0, 1) * o.exposure_phase_jitter * 1e6 / o.fps);
    scene.cameras.push_back(cam);
  }
  return scene;
}

// ----------------------------------------------------------------------------------------- visibility

namespace {

Eigen::Isometry3d WorldFromTag(const SynthTag& tag, const Eigen::Isometry3d& T_world_object) {
  return tag.on_object ? T_world_object * tag.T_parent_tag : tag.T_parent_tag;
}

bool FaceTowards(const Eigen::Isometry3d& T_world_tag, const Eigen::Vector3d& center) {
  const Eigen::Vector3d n = -T_world_tag.linear().col(2);
  return n.dot(center - T_world_tag.translation()) > 1e-9;
}

}  // namespace

std::map<std::string, Eigen::Vector2d> VisiblePoints(const Scene& scene, int cam,
                                                     const Eigen::Isometry3d& T_world_object) {
  const SynthCamera& c = scene.cameras[cam];
  const Eigen::Vector3d center = c.Center();
  std::map<std::string, Eigen::Vector2d> out;
  for (const auto* tags : {&scene.object_tags, &scene.world_tags}) {
    for (const auto& tag : *tags) {
      const Eigen::Isometry3d T_world_tag = WorldFromTag(tag, T_world_object);
      if (!FaceTowards(T_world_tag, center)) continue;
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d p_world = T_world_tag * tag.PointInTag(k);
        Eigen::Vector2d uv;
        if (!c.ProjectWorld(p_world, &uv) || !c.InImage(uv)) continue;
        if (!tag.on_object && scene.OccludedByBox(center, p_world, T_world_object)) continue;
        out[PointId(tag.id, k)] = uv;
      }
    }
  }
  return out;
}

std::vector<int> DetectableTags(const Scene& scene, int cam, const Eigen::Isometry3d& T_world_object,
                                double min_edge_px, double margin_px) {
  const SynthCamera& c = scene.cameras[cam];
  const Eigen::Vector3d center = c.Center();
  std::vector<int> out;
  for (const auto* tags : {&scene.object_tags, &scene.world_tags}) {
    for (const auto& tag : *tags) {
      const Eigen::Isometry3d T_world_tag = WorldFromTag(tag, T_world_object);
      if (!FaceTowards(T_world_tag, center)) continue;
      const double ring = tag.size / scene.tag_border_width * scene.tag_total_width / 2;
      bool ok = true;
      // The tag and its white ring inside the image; (ground tags) no sample of it hidden by the box.
      constexpr int kGrid = 9;
      for (int i = 0; i < kGrid && ok; ++i) {
        for (int j = 0; j < kGrid && ok; ++j) {
          const Eigen::Vector3d p_world =
              T_world_tag * Eigen::Vector3d(-ring + 2 * ring * i / (kGrid - 1), -ring + 2 * ring * j / (kGrid - 1), 0);
          Eigen::Vector2d uv;
          if (!c.ProjectWorld(p_world, &uv) || !c.InImage(uv, margin_px)) ok = false;
          if (ok && !tag.on_object && scene.OccludedByBox(center, p_world, T_world_object)) ok = false;
        }
      }
      if (!ok) continue;
      Eigen::Vector2d corners[4];
      for (int k = 0; k < 4; ++k) c.ProjectWorld(T_world_tag * tag.PointInTag(k), &corners[k]);
      // Size: every edge, and the quad's width across each pair of opposite edges (area / edge length, the
      // parallelogram heights), at least min_edge_px; a face seen nearly edge-on has long edges but no width.
      const auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
      const double area = 0.5 * std::abs(cross(corners[2] - corners[0], corners[3] - corners[1]));
      for (int k = 0; k < 4; ++k) {
        const double edge = (corners[k] - corners[(k + 1) % 4]).norm();
        if (edge < min_edge_px || area / edge < min_edge_px) ok = false;
      }
      if (ok) out.push_back(tag.id);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

Eigen::Matrix<double, 2, 4> AffineApproximation(const Scene& scene, int cam, double* rms_px) {
  const SynthCamera& c = scene.cameras[cam];
  std::vector<Eigen::Vector3d> pts;
  const int n = scene.options.NumFrames();
  for (int f = 0; f < n; ++f) {
    const Eigen::Isometry3d T = scene.PoseAt(scene.ExposureUtime(cam, f)).T_world_object();
    for (const auto& tag : scene.object_tags) {
      for (int k = 0; k < 5; ++k) pts.push_back(T * tag.T_parent_tag * tag.PointInTag(k));
    }
  }
  for (const auto& tag : scene.world_tags) {
    for (int k = 0; k < 5; ++k) pts.push_back(tag.T_parent_tag * tag.PointInTag(k));
  }
  Eigen::MatrixXd A(pts.size(), 4);
  Eigen::MatrixXd b(pts.size(), 2);
  int rows = 0;
  for (const auto& p : pts) {
    Eigen::Vector2d uv;
    if (!c.ProjectWorld(p, &uv)) continue;
    A.row(rows) << p.x(), p.y(), p.z(), 1;
    b.row(rows) = uv.transpose();
    ++rows;
  }
  A.conservativeResize(rows, 4);
  b.conservativeResize(rows, 2);
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(b);  // 4 x 2
  Eigen::Matrix<double, 2, 4> P = X.transpose();
  if (rms_px != nullptr) *rms_px = rows > 0 ? std::sqrt((A * X - b).squaredNorm() / rows) : 0;
  return P;
}

}  // namespace rigrecon::synth
