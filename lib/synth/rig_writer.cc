#include "synth/rig_writer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "camera/calibration_io.h"
#include "common/check.h"
#include "common/logging.h"
#include "io/json_util.h"
#include "synth/random.h"
#include "synth/render.h"

namespace rigrecon::synth {
namespace fs = std::filesystem;
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string FrameFileName(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "frame_%06d.png", frame);
  return buf;
}

std::string IdList(const std::vector<int>& ids) {
  std::string s = "[";
  for (size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  return s + "]";
}


}  // namespace

std::vector<std::vector<bool>> DropPattern(const Scene& scene) {
  const int n = scene.options.NumFrames();
  std::vector<std::vector<bool>> dropped(scene.cameras.size(), std::vector<bool>(n, false));
  if (scene.options.drop_probability <= 0) return dropped;
  for (size_t k = 0; k < scene.cameras.size(); ++k) {
    Random rng(scene.options.seed, 3000 + k);
    for (int f = 0; f < n; ++f) dropped[k][f] = rng.Uniform01() < scene.options.drop_probability;
  }
  return dropped;
}

namespace {
// Intrinsics in rigrecon's pixel convention (libapriltag's: pixel centres at half-integers) from the
// renderer's internal OpenCV convention (pixel centres at integers): cx, cy + kApriltagPixelOffset.
Eigen::Vector4d ProjectK(const SynthCamera& c) {
  return Eigen::Vector4d(c.K[0], c.K[1], c.K[2] + kApriltagPixelOffset, c.K[3] + kApriltagPixelOffset);
}
}  // namespace

io::GroundTruth MakeGroundTruth(const Scene& scene) {
  const SynthOptions& o = scene.options;
  io::GroundTruth gt;
  gt.units = "m";
  for (size_t k = 0; k < scene.cameras.size(); ++k) {
    const SynthCamera& c = scene.cameras[k];
    io::TruthCamera tc;
    tc.id = c.id;
    tc.model = "perspective";
    tc.width = c.width;
    tc.height = c.height;
    tc.K = ProjectK(c);
    tc.T_camera_world = c.T_camera_world.matrix();
    tc.P_affine = AffineApproximation(scene, static_cast<int>(k));
    tc.P_affine->col(3).array() += kApriltagPixelOffset;
    tc.clock_offset_us = c.clock_offset_us;
    tc.distortion = c.distortion;
    gt.cameras.push_back(tc);
  }
  gt.object_tag_size = o.object_tag_size;
  for (const auto& tag : scene.object_tags) {
    gt.object_tag_ids.push_back(tag.id);
    for (int k = 0; k < 5; ++k) gt.object_points[PointId(tag.id, k)] = tag.T_parent_tag * tag.PointInTag(k);
  }
  std::set<int64_t> times;  // union of every camera's exposure times (world clock)
  for (size_t k = 0; k < scene.cameras.size(); ++k) {
    for (int f = 0; f < o.NumFrames(); ++f) times.insert(scene.ExposureUtime(static_cast<int>(k), f));
  }
  for (int64_t ut : times) {
    const ObjectPose pose = scene.PoseAt(ut);
    io::TruthObjectFrame fr;
    fr.utime = ut;
    fr.angle = pose.angle;
    fr.t = pose.t;
    fr.T_world_object = pose.T_world_object().matrix();
    gt.object_frames.push_back(fr);
  }
  gt.world_tag_size = o.world_tag_size;
  for (const auto& tag : scene.world_tags) {
    gt.world_tag_ids.push_back(tag.id);
    for (int k = 0; k < 5; ++k) gt.world_points[PointId(tag.id, k)] = tag.T_parent_tag * tag.PointInTag(k);
  }
  if (o.reference_tag) gt.reference_tag = o.reference_tag_id;
  return gt;
}

io::Observations MakeObservations(const Scene& scene, const std::vector<std::vector<bool>>& dropped) {
  const SynthOptions& o = scene.options;
  io::Observations obs;
  for (const auto& c : scene.cameras) obs.cameras.push_back({c.id, c.width, c.height, ProjectK(c), c.distortion});
  std::vector<Random> noise;
  for (size_t k = 0; k < scene.cameras.size(); ++k) noise.emplace_back(o.seed, 2000 + k);
  for (int f = 0; f < o.NumFrames(); ++f) {
    for (size_t k = 0; k < scene.cameras.size(); ++k) {
      if (dropped[k][f]) continue;
      const int cam = static_cast<int>(k);
      const int64_t ut = scene.ExposureUtime(cam, f);
      io::ObservationFrame fr;
      fr.utime = ut + scene.cameras[k].clock_offset_us;
      fr.camera = scene.cameras[k].id;
      fr.points = VisiblePoints(scene, cam, scene.PoseAt(ut).T_world_object());
      for (auto& [id, uv] : fr.points) uv.array() += kApriltagPixelOffset;  // rigrecon's pixel convention
      if (o.observation_noise_px > 0) {
        for (auto& [id, uv] : fr.points) {
          const double nx = noise[k].Normal(), ny = noise[k].Normal();
          uv += o.observation_noise_px * Eigen::Vector2d(nx, ny);
        }
      }
      obs.frames.push_back(std::move(fr));
    }
  }
  io::TagRoles roles;  // the same split as the rig YAML's tags: section
  for (const auto& t : scene.object_tags) roles.object_ids.push_back(t.id);
  for (const auto& t : scene.world_tags) {
    if (!(o.reference_tag && t.id == o.reference_tag_id)) roles.world_ids.push_back(t.id);
  }
  if (o.reference_tag) roles.reference_id = o.reference_tag_id;
  obs.tags = roles;
  return obs;
}

std::string MakeRigYaml(const Scene& scene, const std::string& name) {
  const SynthOptions& o = scene.options;
  std::vector<int> object_ids, world_ids;
  for (const auto& t : scene.object_tags) object_ids.push_back(t.id);
  for (const auto& t : scene.world_tags) {
    if (!(o.reference_tag && t.id == o.reference_tag_id)) world_ids.push_back(t.id);
  }
  const int64_t period_us = std::llround(1e6 / o.fps);
  std::ostringstream y;
  y << "# Written by rigrecon-synth (seed " << o.seed << "): runs the pipeline on the rendered images.\n"
    << "# Sources are relative to this file. Ground truth: groundtruth.json; exact points: observations.json.\n"
    << "rig: " << name << "\n"
    << "lcm:\n"
    << "  url: \"udpm://239.255.76.67:7667?ttl=0\"   # loopback only; ttl=1 to reach the LAN\n"
    << "  channel_prefix: \"\"\n"
    << "  channel_suffix: \"\"\n"
    << "tags:\n"
    << "  family: " << o.family << "\n"
    << "  object_ids: " << IdList(object_ids) << "\n"
    << "  world_ids: " << IdList(world_ids) << "\n";
  if (o.reference_tag) y << "  reference_id: " << o.reference_tag_id << "\n";
  y << "  object_tag_size: " << o.object_tag_size << "   # m, border square: metric scale (docs/math.md §D.3)\n"
    << "  world_tag_size: " << o.world_tag_size << "\n";
  y << "detector:\n"
    << "  quad_decimate: 2.0\n"
    << "  quad_sigma: 0.0\n"
    << "  nthreads: 1\n"
    << "  refine_edges: true\n"
    << "  decode_sharpening: 0.25\n"
    << "  max_hamming: 0\n"
    << "  min_decision_margin: 0.0\n"
    << "cameras:\n";
  for (const auto& c : scene.cameras) {
    y << "  - id: " << c.id << "\n"
      << "    backend: images\n"
      << "    source: " << c.id << "\n"
      << "    timestamps: " << c.id << "/timestamps.txt\n"
      << "    fps: " << c.fps << "\n"
      << "    rate: realtime\n"
      << "    loop: false\n"
      << "    intrinsics: " << c.id << ".yaml\n"
      << "    clock_offset_us: " << c.clock_offset_us << "\n";
  }
  // Window F = 60 frames (step 10), fewer for short renders so that a few windows fit (>= 20 > the 14 the
  // trigonometric step needs, docs/math.md §A.2).
  const int window = std::clamp(o.NumFrames() / 3, 20, 60);
  y << "reconstruct:\n"
    << "  window: " << window << "\n"
    << "  step: " << std::max(5, window / 6) << "\n"
    << "  period_us: " << period_us << "\n"
    << "  sync_tolerance_us: " << std::max<int64_t>(40000, std::llround(1.2 * period_us)) << "\n"
    << "  keyframe_history: 600\n"
    << "  refine: true\n";
  return y.str();
}

RenderSummary WriteRig(const SynthOptions& options, const std::string& out_dir, bool images) {
  const auto t_start = std::chrono::steady_clock::now();
  auto log = GetLogger("synth");
  const Scene scene = BuildScene(options);
  const SynthOptions& o = scene.options;
  const int n = o.NumFrames();
  const int K = static_cast<int>(scene.cameras.size());
  RenderSummary summary;
  summary.cameras = K;
  summary.frames_per_camera = n;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw InputError("cannot create " + out_dir + ": " + ec.message());
  for (const auto& c : scene.cameras) {
    const fs::path dir = fs::path(out_dir) / c.id;
    fs::create_directories(dir, ec);
    if (ec) throw InputError("cannot create " + dir.string() + ": " + ec.message());
    for (const auto& e : fs::directory_iterator(dir)) {  // stale frames of an earlier render
      const std::string f = e.path().filename().string();
      if (f.rfind("frame_", 0) == 0 && e.path().extension() == ".png") fs::remove(e.path());
    }
  }

  const auto dropped = DropPattern(scene);
  const io::GroundTruth gt = MakeGroundTruth(scene);
  const io::Observations obs = MakeObservations(scene, dropped);
  io::WriteGroundTruth(gt, (fs::path(out_dir) / "groundtruth.json").string());
  io::WriteObservations(obs, (fs::path(out_dir) / "observations.json").string());
  io::WriteTextFile((fs::path(out_dir) / "rig.yaml").string(), MakeRigYaml(scene, "synth-" + std::to_string(o.seed)));
  for (const auto& f : obs.frames) summary.observed_points += static_cast<int>(f.points.size());

  io::Json info;
  info["format"] = "rigrecon.synth_info/1";
  info["pixel_convention"] = "centre of the top-left pixel = (0, 0), x right, y down (libapriltag)";
  info["seed"] = o.seed;
  info["image_size"] = {o.width, o.height};
  info["fps"] = o.fps;
  info["frames_per_camera"] = n;
  info["motion"] = MotionTypeName(o.motion);
  info["family"] = o.family;
  info["supersample"] = o.supersample;
  info["blur_sigma_px"] = o.blur_sigma_px;
  info["image_noise_sigma"] = o.image_noise_sigma;
  info["observation_noise_px"] = o.observation_noise_px;
  info["drop_probability"] = o.drop_probability;
  info["cameras"] = io::Json::array();
  for (int k = 0; k < K; ++k) {
    const SynthCamera& c = scene.cameras[k];
    double rms = 0;
    AffineApproximation(scene, k, &rms);
    summary.affine_rms_px.push_back(rms);
    const Eigen::Vector3d center = c.Center();
    const int kept = static_cast<int>(std::count(dropped[k].begin(), dropped[k].end(), false));
    summary.frames_dropped += n - kept;
    info["cameras"].push_back({{"id", c.id},
                               {"center", io::VectorToJson(center)},
                               {"distance_m", center.norm()},
                               {"elevation_deg", std::asin(center.z() / center.norm()) * 180 / 3.14159265358979323846},
                               {"focal_px", c.K[0]},
                               {"affine_rms_px", rms},
                               {"frames_written", kept},
                               {"frames_dropped", n - kept},
                               {"clock_offset_us", c.clock_offset_us},
                               {"phase_us", c.phase_us},
                               {"fps", c.fps}});
    std::ostringstream ts;
    for (int f = 0; f < n; ++f) {
      if (!dropped[k][f]) ts << scene.ExposureUtime(k, f) + c.clock_offset_us << "\n";
    }
    io::WriteTextFile((fs::path(out_dir) / c.id / "timestamps.txt").string(), ts.str());
    // OpenCV's calibration layout and pixel convention (lib/camera converts): the file means what it means
    // to every OpenCV tool.
    camera::WriteOpenCvCalibration(c.FileModel(), (fs::path(out_dir) / (c.id + ".yaml")).string());
  }
  io::WriteTextFile((fs::path(out_dir) / "synth_info.json").string(), io::DumpJson(info, 2) + "\n");
  summary.scene_seconds = Seconds(t_start);
  if (!images) {
    summary.total_seconds = Seconds(t_start);
    return summary;
  }

  // Images: cameras in parallel; each camera's output depends only on (options, camera), not on threads.
  const auto t_render = std::chrono::steady_clock::now();
  const int cv_threads = cv::getNumThreads();
  cv::setNumThreads(1);  // we parallelise over cameras ourselves
  std::atomic<int> next_camera{0}, images_done{0}, workers_left{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  const int total_images = K * n - summary.frames_dropped;
  auto worker = [&]() {
    try {
      for (int k = next_camera++; k < K; k = next_camera++) {
        CameraRenderer renderer(scene, k);
        const SynthCamera& c = scene.cameras[k];
        const fs::path dir = fs::path(out_dir) / c.id;
        cv::VideoWriter video;
        if (o.video != "none") {
          const std::string path = (fs::path(out_dir) / (c.id + "." + o.video)).string();
          const int fourcc = o.video == "avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                              : cv::VideoWriter::fourcc('F', 'F', 'V', '1');
          if (!video.open(path, cv::CAP_FFMPEG, fourcc, o.fps, cv::Size(c.width, c.height), false)) {
            throw InputError("cannot open a video writer for " + path);
          }
        }
        // Huffman-only deflate: 9 % less CPU than the default strategy for +8 % size (bench/RESULTS.md, synth).
        const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, o.png_compression, cv::IMWRITE_PNG_STRATEGY,
                                      cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY};
        for (int f = 0; f < n; ++f) {
          if (dropped[k][f]) continue;
          cv::Mat img = renderer.Render(scene.PoseAt(scene.ExposureUtime(k, f)).T_world_object());
          renderer.Degrade(img, f);
          const std::string path = (dir / FrameFileName(f)).string();
          if (!cv::imwrite(path, img, png)) throw InputError("cannot write " + path);
          if (video.isOpened()) video.write(img);
          ++images_done;
        }
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next_camera = K;
    }
    --workers_left;
  };
  const int nthreads = std::min(o.threads, K);
  workers_left = nthreads;
  std::vector<std::thread> threads;
  for (int i = 0; i < nthreads; ++i) threads.emplace_back(worker);
  auto last_print = std::chrono::steady_clock::now();
  while (workers_left > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (o.progress && Seconds(last_print) >= 5) {
      last_print = std::chrono::steady_clock::now();
      const int done = images_done;
      const double el = Seconds(t_render);
      log->info("rendered {}/{} images ({:.0f} %), {:.1f} s, about {:.0f} s left", done, total_images,
                100.0 * done / std::max(1, total_images), el, done > 0 ? el * (total_images - done) / done : 0.0);
    }
  }
  for (auto& t : threads) t.join();
  cv::setNumThreads(cv_threads);
  if (error) std::rethrow_exception(error);
  summary.images_written = images_done;
  summary.render_seconds = Seconds(t_render);
  summary.total_seconds = Seconds(t_start);
  if (o.progress) {
    log->info("wrote {} images of {} cameras into {} in {:.1f} s ({:.1f} ms per image)", summary.images_written, K,
              out_dir, summary.render_seconds, 1e3 * summary.render_seconds / std::max(1, summary.images_written));
  }
  return summary;
}

}  // namespace rigrecon::synth
