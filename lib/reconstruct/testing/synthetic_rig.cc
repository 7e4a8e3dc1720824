#include "reconstruct/testing/synthetic_rig.h"

#include "bus/log_reader.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>

#include <Eigen/Dense>
#include <lcm/lcm-cpp.hpp>

namespace rigrecon::reconstruct::testing {
namespace {

Eigen::Matrix3d Rz(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

Eigen::Matrix2d Rot2(double a) {
  Eigen::Matrix2d r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

struct TagSpec {
  int id;
  Eigen::Vector3d centre, u, v;  // face axes
  double half;
};

void AddTag(const TagSpec& t, std::map<std::string, Eigen::Vector3d>* points, std::map<int, Eigen::Vector3d>* normals) {
  const int sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k) {
    (*points)[std::to_string(t.id) + ":" + std::to_string(k)] = t.centre + t.half * (sx[k] * t.u + sy[k] * t.v);
  }
  (*points)[std::to_string(t.id) + ":c"] = t.centre;
  (*normals)[t.id] = t.u.cross(t.v).normalized();
}

}  // namespace

SyntheticRig::SyntheticRig(SceneOptions options) : options_(std::move(options)) {
  options_.clock_offset_us.resize(static_cast<std::size_t>(options_.num_cameras), 0);
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  // Box 0.5 x 0.3 x 0.2 (object frame at its centre): two tags on top, one per side.
  AddTag({0, {-0.12, 0, 0.1}, X, Y, 0.08}, &object_points_, &object_tag_normal_);
  AddTag({1, {0.12, 0, 0.1}, X, Y, 0.08}, &object_points_, &object_tag_normal_);
  AddTag({2, {0.25, 0, 0}, Y, Z, 0.07}, &object_points_, &object_tag_normal_);
  AddTag({3, {-0.25, 0, 0}, -Y, Z, 0.07}, &object_points_, &object_tag_normal_);
  AddTag({4, {0, 0.15, 0}, -X, Z, 0.07}, &object_points_, &object_tag_normal_);
  AddTag({5, {0, -0.15, 0}, X, Z, 0.07}, &object_points_, &object_tag_normal_);
  // World: reference tag 20 and tag 10 flat on the ground, tag 11 on a vertical board.
  AddTag({20, {0.9, -0.6, 0}, X, Y, 0.15}, &world_points_, &world_tag_normal_);
  AddTag({10, {-0.9, 0.6, 0}, X, Y, 0.1}, &world_points_, &world_tag_normal_);
  AddTag({11, {-0.8, -0.8, 0.25}, Eigen::Vector3d(0.8, -0.6, 0), Z, 0.1}, &world_points_, &world_tag_normal_);
  const double rho = 200;  // px per m
  for (int k = 0; k < options_.num_cameras; ++k) {
    const double az = M_PI / 4 + k * 2 * M_PI / options_.num_cameras + 0.1 * k;
    const double el = 0.55 + 0.08 * k;
    const Eigen::Vector3d to_cam(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d zc = -to_cam;
    const Eigen::Vector3d xc = zc.cross(Z).normalized();
    const Eigen::Vector3d yc = zc.cross(xc);
    Eigen::Matrix<double, 2, 4> P;
    P.row(0) << rho * xc.transpose(), options_.width / 2.0;
    P.row(1) << rho * yc.transpose(), options_.height / 2.0;
    P_.push_back(P);
    forward_.push_back(zc);
  }
  Generate();
}

double SyntheticRig::Angle(int64_t rig_utime) const {
  const double s = static_cast<double>(rig_utime - Origin()) * 1e-6;
  if (options_.straight_line) return 0.4;
  return 0.9 * std::sin(0.8 * s) + 0.3 * s;
}

Eigen::Vector2d SyntheticRig::Translation(int64_t rig_utime) const {
  const double s = static_cast<double>(rig_utime - Origin()) * 1e-6;
  if (options_.straight_line) return {-0.3 + 0.06 * s, 0.1 - 0.03 * s};
  return {0.35 * std::sin(1.1 * s + 0.3), 0.25 * std::sin(1.7 * s)};
}

Eigen::Vector2d SyntheticRig::Project(int camera, const Eigen::Vector3d& s, int64_t rig_utime) const {
  const Eigen::Vector2d t = Translation(rig_utime);
  const Eigen::Vector3d Xw = Rz(Angle(rig_utime)) * s + Eigen::Vector3d(t.x(), t.y(), 0);
  return P(camera).leftCols<3>() * Xw + P(camera).col(3);
}

void SyntheticRig::Generate() {
  std::mt19937_64 rng(options_.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double period = 1e6 / options_.fps;
  const int n_frames = static_cast<int>(std::floor(options_.duration_s * options_.fps));
  struct Item {
    int64_t arrival;
    int camera;
    tag_frame_t frame;
  };
  std::vector<Item> items;
  for (int k = 0; k < options_.num_cameras; ++k) {
    const int64_t phase = (7919 * static_cast<int64_t>(k)) % static_cast<int64_t>(period);
    int64_t seq = options_.first_seq;
    bool down = false;
    for (int n = 0; n < n_frames; ++n) {
      const int64_t rig_utime = options_.start_utime + phase + static_cast<int64_t>(std::llround(n * period));
      const double s = static_cast<double>(rig_utime - options_.start_utime) * 1e-6;
      bool in_outage = false;
      for (const Outage& o : options_.outages) in_outage = in_outage || (o.camera == k && s >= o.from_s && s < o.to_s);
      if (in_outage) {
        down = true;
        continue;
      }
      if (down) {  // the daemon restarted
        down = false;
        seq = 0;
      }
      const int64_t my_seq = seq++;
      if (options_.drop_probability > 0 && uni(rng) < options_.drop_probability) continue;
      tag_frame_t f{};
      f.utime = rig_utime + options_.clock_offset_us[static_cast<std::size_t>(k)];
      for (const ClockStep& c : options_.clock_steps) f.utime += (c.camera == k && s >= c.at_s) ? c.step_us : 0;
      f.seq = my_seq;
      f.camera_id = CameraId(k);
      f.width = options_.width;
      f.height = options_.height;
      f.capture_utime = f.utime + 3000;
      f.detect_time_us = 2000;
      f.source = "synthetic:" + std::to_string(n);
      const Eigen::Matrix3d R = Rz(Angle(rig_utime));
      const Eigen::Vector2d t = Translation(rig_utime);
      auto add = [&](int id, bool moving, const std::map<std::string, Eigen::Vector3d>& pts, const Eigen::Vector3d& normal) {
        const Eigen::Vector3d n_world = moving ? Eigen::Vector3d(R * normal) : normal;
        if (n_world.dot(forward_[static_cast<std::size_t>(k)]) > -0.2) return;  // facing away or grazing
        tag_detection_t d{};
        d.utime = f.utime;
        d.seq = f.seq;
        d.id = id;
        d.hamming = 0;
        d.decision_margin = 50.0f;
        Eigen::Vector2d px[5];
        for (int c = 0; c < 5; ++c) {
          const std::string pid = std::to_string(id) + ":" + (c < 4 ? std::to_string(c) : std::string("c"));
          const Eigen::Vector3d& p = pts.at(pid);
          const Eigen::Vector3d Xw = moving ? Eigen::Vector3d(R * p + Eigen::Vector3d(t.x(), t.y(), 0)) : p;
          px[c] = P(k).leftCols<3>() * Xw + P(k).col(3);
          if (options_.noise_px > 0) px[c] += options_.noise_px * Eigen::Vector2d(noise(rng), noise(rng));
          if (px[c].x() < 0 || px[c].y() < 0 || px[c].x() > options_.width - 1 || px[c].y() > options_.height - 1) return;
        }
        for (int c = 0; c < 4; ++c) {
          d.corners[c][0] = px[c].x();
          d.corners[c][1] = px[c].y();
        }
        d.center[0] = px[4].x();
        d.center[1] = px[4].y();
        f.detections.push_back(d);
      };
      for (const auto& [id, normal] : object_tag_normal_) add(id, true, object_points_, normal);
      for (const auto& [id, normal] : world_tag_normal_) add(id, false, world_points_, normal);
      f.num_detections = static_cast<int32_t>(f.detections.size());
      items.push_back({rig_utime + options_.transport_delay_us + 100 * k, k, std::move(f)});
    }
  }
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.arrival != b.arrival ? a.arrival < b.arrival : a.camera < b.camera;
  });
  for (Item& it : items) {
    arrival_.push_back(it.arrival);
    frames_.push_back(std::move(it.frame));
  }
}

config::RigConfig SyntheticRig::Config(int window, int step, bool configure_offsets) const {
  config::RigConfig c;
  c.name = "synthetic";
  c.lcm.url = "memq://";
  c.tags.object_ids = {0, 1, 2, 3, 4, 5};
  c.tags.world_ids = {10, 11};
  c.tags.reference_id = 20;
  for (int k = 0; k < options_.num_cameras; ++k) {
    config::CameraConfig cam;
    cam.id = CameraId(k);
    cam.source = "synthetic";
    cam.fps = options_.fps;
    cam.clock_offset_us = configure_offsets ? options_.clock_offset_us[static_cast<std::size_t>(k)] : 0;
    c.cameras.push_back(cam);
  }
  c.reconstruct.window = window;
  c.reconstruct.step = step;
  c.reconstruct.period_us = static_cast<int64_t>(std::llround(1e6 / options_.fps));
  c.reconstruct.sync_tolerance_us = static_cast<int64_t>(std::llround(1.2e6 / options_.fps));
  c.reconstruct.keyframe_history = std::max(window, 300);
  c.reconstruct.refine = true;
  c.reconstruct.max_buffer_frames = 64;
  // Told the true offsets, the live estimation (on by default) could only confirm them: off, to keep the tests
  // that are not about it fast (lib/reconstruct/clock_*_test.cc turn it on where they need it).
  c.reconstruct.clock.estimate = !configure_offsets;
  return c;
}

std::vector<LogEvent> SyntheticRig::Events(const std::string& prefix, const std::string& suffix) const {
  std::vector<LogEvent> out;
  out.reserve(frames_.size());
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    LogEvent e;
    e.timestamp = arrival_[i];
    e.channel = prefix + "TAGS_" + frames_[i].camera_id + suffix;
    e.data.resize(static_cast<std::size_t>(frames_[i].getEncodedSize()));
    frames_[i].encode(e.data.data(), 0, static_cast<int>(e.data.size()));
    out.push_back(std::move(e));
  }
  return out;
}

io::GroundTruth SyntheticRig::GroundTruth() const {
  io::GroundTruth gt;
  for (int k = 0; k < options_.num_cameras; ++k) {
    io::TruthCamera c;
    c.id = CameraId(k);
    c.model = "affine";
    c.width = options_.width;
    c.height = options_.height;
    c.P_affine = P(k);
    c.clock_offset_us = options_.clock_offset_us[static_cast<std::size_t>(k)];
    gt.cameras.push_back(c);
  }
  gt.object_tag_ids = {0, 1, 2, 3, 4, 5};
  gt.object_points = object_points_;
  const double period = 1e6 / options_.fps;
  for (int n = 0; n < static_cast<int>(options_.duration_s * options_.fps); ++n) {
    io::TruthObjectFrame f;
    f.utime = options_.start_utime + static_cast<int64_t>(std::llround(n * period));
    f.angle = Angle(f.utime);
    f.t = Translation(f.utime);
    f.T_world_object.topLeftCorner<3, 3>() = Rz(f.angle);
    f.T_world_object(0, 3) = f.t.x();
    f.T_world_object(1, 3) = f.t.y();
    gt.object_frames.push_back(f);
  }
  gt.world_tag_ids = {10, 11, 20};
  gt.reference_tag = 20;
  gt.world_points = world_points_;
  return gt;
}

void WriteLog(const std::string& path, const std::vector<LogEvent>& events) {
  lcm::LogFile log(path, "w");
  if (!log.good()) throw std::runtime_error("cannot write log " + path);
  for (const LogEvent& e : events) {
    lcm::LogEvent le;
    le.eventnum = 0;
    le.timestamp = e.timestamp;
    le.channel = e.channel;
    le.datalen = static_cast<int32_t>(e.data.size());
    le.data = const_cast<uint8_t*>(e.data.data());
    if (log.writeEvent(&le) != 0) throw std::runtime_error("cannot write an event to " + path);
  }
}

std::vector<LogEvent> ReadLog(const std::string& path) {
  bus::LogReader log(path);  // the one bounded reader (bus/log_reader.h)
  std::vector<LogEvent> out;
  bus::LogEvent e;
  while (log.Next(&e)) out.push_back({e.timestamp, e.channel, e.data});
  return out;
}

planar::PlanarResult OracleSolver::Solve(const io::Observations& obs, const planar::PlanarPipelineOptions&) {
  ++calls_;
  planar::PlanarResult e;
  std::vector<int64_t> utimes;
  std::vector<double> angles;
  std::vector<Eigen::Vector2d> ts;
  struct Camera {
    std::string id;
    Eigen::Matrix<double, 2, 4> P = Eigen::Matrix<double, 2, 4>::Zero();
    double rho = 0;
    std::map<std::string, Eigen::Vector3d> points;
  };
  std::set<int64_t> times;
  for (const auto& f : obs.frames) times.insert(f.utime);
  if (times.size() < 14) {
    return planar::FailedPlanarResult(planar::PlanarMotionStatus::kTooFewFrames,
                                      std::to_string(times.size()) + " frames; the trigonometric step needs 14 (MATH A.2)");
  }
  e.status = planar::PlanarMotionStatus::kOk;
  e.message = "oracle";
  e.ambiguities = {{planar::PlanarAmbiguity::kAxisTranslationPerCamera, ""}};
  // Random gauge (MATH A.9), written as the window -> rig map of continuity.h and inverted here.
  std::mt19937_64 rng(static_cast<uint64_t>(*times.begin()));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double sig = 1, phi = 0, psi = 0;
  int eps = 1;
  Eigen::Vector2d dP = Eigen::Vector2d::Zero(), dS = Eigen::Vector2d::Zero();
  if (random_gauge_) {
    sig = std::exp(0.5 * u(rng));
    phi = M_PI * u(rng);
    eps = u(rng) < 0 ? -1 : 1;
    dP = Eigen::Vector2d(u(rng), u(rng));
    psi = M_PI * u(rng);
    dS = Eigen::Vector2d(0.2 * u(rng), 0.2 * u(rng));
  }
  Eigen::Matrix2d M = sig * Rot2(phi) * Eigen::Vector2d(1.0, eps).asDiagonal();
  Eigen::Matrix3d G3 = Eigen::Matrix3d::Zero();
  G3.topLeftCorner<2, 2>() = M;
  G3(2, 2) = sig;
  const Eigen::Matrix3d G3inv = G3.inverse();
  for (int64_t t : times) {
    utimes.push_back(t);
    const double a_rig = rig_->Angle(t);
    const double a_win = eps * (a_rig + psi);
    angles.push_back(std::atan2(std::sin(a_win), std::cos(a_win)));
    ts.push_back(M.inverse() * (rig_->Translation(t) - dP + Rot2(a_rig) * dS));
  }
  double sq = 0;
  int n = 0;
  for (const auto& cam : obs.cameras) {
    int k = -1;
    for (int i = 0; i < rig_->options().num_cameras; ++i) {
      if (rig_->CameraId(i) == cam.id) k = i;
    }
    if (k < 0) continue;
    const double gamma = random_gauge_ ? 0.05 * u(rng) : 0.0;
    Camera c;
    c.id = cam.id;
    const Eigen::Matrix<double, 2, 3> C = rig_->P(k).leftCols<3>();
    c.P.leftCols<3>() = C * G3;
    c.P.col(3) = rig_->P(k).col(3) + C.leftCols<2>() * dP + C.col(2) * gamma;
    c.rho = C.row(0).norm() * sig;
    for (const auto& f : obs.frames) {
      if (f.camera != cam.id) continue;
      for (const auto& [id, x] : f.points) {
        if (c.points.count(id)) continue;
        const Eigen::Vector3d s_rig = rig_->object_points().at(id);
        Eigen::Vector3d d(dS.x(), dS.y(), gamma);
        const Eigen::Vector3d rotated = s_rig - d;
        Eigen::Vector3d un;
        un.head<2>() = Rot2(-psi) * rotated.head<2>();
        un.z() = rotated.z();
        c.points[id] = G3inv * un;
      }
    }
    // Self-check of the gauge algebra: the window's own model reproduces the exact projections.
    for (std::size_t fi = 0; fi < utimes.size(); ++fi) {
      for (const auto& [id, s] : c.points) {
        const Eigen::Vector3d Xw = Rz(angles[fi]) * s + Eigen::Vector3d(ts[fi].x(), ts[fi].y(), 0);
        const Eigen::Vector2d x = c.P.leftCols<3>() * Xw + c.P.col(3);
        const Eigen::Vector2d exact = rig_->Project(k, rig_->object_points().at(id), utimes[fi]);
        max_self_check_px_ = std::max(max_self_check_px_, (x - exact).norm());
      }
    }
    for (const auto& f : obs.frames) {
      if (f.camera != cam.id) continue;
      const auto it = std::find(utimes.begin(), utimes.end(), f.utime);
      const std::size_t fi = static_cast<std::size_t>(it - utimes.begin());
      for (const auto& [id, x] : f.points) {
        const Eigen::Vector3d& s = c.points.at(id);
        const Eigen::Vector3d Xw = Rz(angles[fi]) * s + Eigen::Vector3d(ts[fi].x(), ts[fi].y(), 0);
        sq += (c.P.leftCols<3>() * Xw + c.P.col(3) - x).squaredNorm();
        ++n;
      }
    }
    planar::PlanarCameraSolution pc;
    pc.id = c.id;
    pc.P = c.P;
    pc.rho = c.rho;
    for (const auto& [id, s] : c.points) pc.SetPoint(id, s);
    e.solution.cameras.push_back(std::move(pc));
  }
  e.solution.utimes = utimes;
  e.solution.angle = Eigen::Map<const Eigen::VectorXd>(angles.data(), static_cast<Eigen::Index>(angles.size()));
  e.solution.t.resize(2, static_cast<Eigen::Index>(ts.size()));
  for (std::size_t f = 0; f < ts.size(); ++f) e.solution.t.col(static_cast<Eigen::Index>(f)) = ts[f];
  e.rms_px = n > 0 ? std::sqrt(sq / n) : 0.0;
  e.rms_closed_form_px = e.rms_px;
  return e;
}

RigModel TruthRigModel(const SyntheticRig& rig) {
  RigModel m;
  for (int k = 0; k < rig.options().num_cameras; ++k) {
    planar::PlanarCameraSolution c;
    c.id = rig.CameraId(k);
    c.P = rig.P(k);
    c.rho = rig.P(k).row(0).leftCols<3>().norm();
    for (const auto& [id, s] : rig.object_points()) c.SetPoint(id, s);
    m.cameras[c.id] = c;
    m.camera_weight[c.id] = 1;
  }
  m.windows_merged = 1;
  return m;
}

std::deque<sync::SyncedFrame> TruthSyncedFrames(const SyntheticRig& rig, int64_t t0, int count, int64_t dt) {
  std::deque<sync::SyncedFrame> frames;
  for (int i = 0; i < count; ++i) {
    sync::SyncedFrame f;
    f.utime = t0 + i * dt;
    f.newest_exposure_utime = f.utime;
    for (int k = 0; k < rig.options().num_cameras; ++k) {
      sync::PointMap points;
      for (const auto& [id, s] : rig.object_points()) points[id] = rig.Project(k, s, f.utime);
      f.points.push_back(std::move(points));
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

io::Observations TruthWindowObservations(const SyntheticRig& rig, int64_t t0, int frames, int64_t dt) {
  io::Observations obs;
  for (int k = 0; k < rig.options().num_cameras; ++k) {
    obs.cameras.push_back({rig.CameraId(k), rig.options().width, rig.options().height, std::nullopt, {}});
    for (int f = 0; f < frames; ++f) {
      io::ObservationFrame of;
      of.utime = t0 + f * dt;
      of.camera = rig.CameraId(k);
      for (const auto& [id, s] : rig.object_points()) of.points[id] = rig.Project(k, s, of.utime);
      obs.frames.push_back(of);
    }
  }
  return obs;
}

}  // namespace rigrecon::reconstruct::testing
