// rigrecon-synth's outputs: determinism, the motion's 5-D span, observations.json against the images,
// timestamps / drops / clock offsets / noise, rig.yaml, and option checks.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <unistd.h>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <yaml-cpp/yaml.h>

#include "common/check.h"
#include "io/groundtruth.h"
#include "io/json_util.h"
#include "io/observations.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"
#include "synth/test_util.h"

namespace rigrecon::synth {
namespace {
namespace fs = std::filesystem;

fs::path TempRoot() { return fs::temp_directory_path() / ("rigrecon_synth_test_" + std::to_string(::getpid())); }

fs::path TempDir(const std::string& name) {
  const fs::path p = TempRoot() / name;
  fs::remove_all(p);
  return p;
}

// Removes this process's render folders when the test program ends.
class TempCleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(TempRoot()); }
};
const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new TempCleanup);

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::map<std::string, std::string> AllFiles(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = Slurp(e.path());
  }
  return out;
}

SynthOptions Quick() {
  SynthOptions o = PresetOptions("small");
  o.duration_s = 1.5;
  o.progress = false;
  return o;
}

TEST(RigWriter, SameSeedGivesIdenticalFilesAndAnotherSeedDoesNot) {
  SynthOptions o = Quick();
  o.image_noise_sigma = 2;
  o.observation_noise_px = 0.5;
  o.drop_probability = 0.1;
  o.random_clock_offset_us = 5000;
  const fs::path a = TempDir("det_a"), b = TempDir("det_b"), c = TempDir("det_c");
  WriteRig(o, a.string());
  o.threads = 1;  // thread count must not matter
  WriteRig(o, b.string());
  const auto fa = AllFiles(a), fb = AllFiles(b);
  ASSERT_GT(fa.size(), 20u);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(bytes == fb.at(name)) << name << " differs between two runs with the same seed";
  }
  o.seed = 2;
  WriteRig(o, c.string());
  const auto fc = AllFiles(c);
  EXPECT_NE(fa.at("observations.json"), fc.at("observations.json"));
  EXPECT_NE(fa.at("groundtruth.json"), fc.at("groundtruth.json"));
}

// W: rows = frames, columns = (camera, point, image row) under each camera's affine approximation P_affine.
// For planar motion W = M A with M = (cos, 1 - cos, sin, t1, t2) per frame (docs/math.md §A.0): rank <= 5 exactly.
Eigen::VectorXd TrajectorySingularValues(const Scene& scene, int first_frame, int num_frames) {
  const io::GroundTruth gt = MakeGroundTruth(scene);
  const int cols = static_cast<int>(gt.cameras.size() * gt.object_points.size() * 2);
  Eigen::MatrixXd W(num_frames, cols);
  for (int f = 0; f < num_frames; ++f) {
    const Eigen::Isometry3d T = scene.PoseAt(scene.ExposureUtime(0, first_frame + f)).T_world_object();
    int col = 0;
    for (const auto& cam : gt.cameras) {
      for (const auto& [id, s] : gt.object_points) {
        const Eigen::Vector2d x = *cam.P_affine * (T * s).homogeneous();
        W(f, col++) = x.x();
        W(f, col++) = x.y();
      }
    }
  }
  return Eigen::JacobiSVD<Eigen::MatrixXd>(W).singularValues();
}

// A healthy gap: sigma_5 (px) at least 5x the largest singular value of a matrix of W's size filled with 1 px
// Gaussian noise (about sqrt(rows) + sqrt(cols)), so that the 5-D subspace stands out of pixel noise; and
// sigma_6 at round-off (exact rank 5).
void ExpectSpans(const Eigen::VectorXd& sv, int rows, int cols, const std::string& what) {
  const double noise_floor = std::sqrt(double(rows)) + std::sqrt(double(cols));
  std::printf("  %s: sigma_5 = %.1f px (%.1fx the 1 px noise floor), sigma_6 / sigma_1 = %.2g\n", what.c_str(), sv[4],
              sv[4] / noise_floor, sv[5] / sv[0]);
  EXPECT_GT(sv[4], 5 * noise_floor) << what;
  EXPECT_LT(sv[5], 1e-9 * sv[0]) << what;
}

TEST(Motion, DefaultTrajectorySpansTheFiveDimensionalSubspace) {
  const Scene scene = BuildScene(PresetOptions("default"));
  const int n = scene.options.NumFrames(), cols = 4 * 25 * 2;
  ExpectSpans(TrajectorySingularValues(scene, 0, n), n, cols, "whole run");
  // Every service window of 60 frames (2 s) spans it too (docs/math.md §C.1: smooth motion over a short window is
  // the weak case).
  Eigen::VectorXd worst;
  for (int f0 = 0; f0 + 60 <= n; f0 += 15) {
    const Eigen::VectorXd w = TrajectorySingularValues(scene, f0, 60);
    if (worst.size() == 0 || w[4] < worst[4]) worst = w;
  }
  ExpectSpans(worst, 60, cols, "worst 60-frame window");
}

TEST(Motion, SmallPresetSpansItToo) {
  const Scene scene = BuildScene(PresetOptions("small"));
  ExpectSpans(TrajectorySingularValues(scene, 0, scene.options.NumFrames()), scene.options.NumFrames(), 200, "small");
}

TEST(Motion, DegenerateMotionTypesHaveTheRankOfMathC5) {
  const std::pair<MotionType, int> cases[] = {{MotionType::kCircle, 3}, {MotionType::kTurntable, 3},
                                              {MotionType::kTranslation, 3}, {MotionType::kLine, 4},
                                              {MotionType::kLissajous, 5}};
  for (const auto& [type, rank] : cases) {
    SCOPED_TRACE(MotionTypeName(type));
    SynthOptions o = PresetOptions("small");
    o.motion = type;
    const Scene scene = BuildScene(o);
    const Eigen::VectorXd sv = TrajectorySingularValues(scene, 0, o.NumFrames());
    EXPECT_GT(sv[rank - 1], 1e-3 * sv[0]);
    if (rank < sv.size()) {
      EXPECT_LT(sv[rank], 1e-9 * sv[0]);
    }
  }
}

TEST(RigWriter, ObservationsAgreeWithTheImagesAndTimestamps) {
  SynthOptions o = Quick();
  o.drop_probability = 0.15;
  o.clock_offsets_us = {0, 1500, -2500, 40000};
  const fs::path dir = TempDir("obs");
  const RenderSummary summary = WriteRig(o, dir.string());
  EXPECT_GT(summary.frames_dropped, 0);
  const io::Observations obs = io::ReadObservations((dir / "observations.json").string());
  const io::GroundTruth gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  const Scene scene = BuildScene(o);
  ASSERT_EQ(obs.cameras.size(), 4u);
  ASSERT_EQ(gt.cameras.size(), 4u);
  std::vector<double> errors;
  int checked_tags = 0;
  for (size_t k = 0; k < scene.cameras.size(); ++k) {
    const std::string id = scene.cameras[k].id;
    SCOPED_TRACE(id);
    EXPECT_EQ(gt.cameras[k].clock_offset_us, o.clock_offsets_us[k]);
    // Files in name order = timestamps.txt order = this camera's observation frames.
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir / id)) {
      if (e.path().extension() == ".png") files.push_back(e.path().filename().string());
    }
    std::sort(files.begin(), files.end());
    std::vector<int64_t> stamps;
    std::ifstream ts(dir / id / "timestamps.txt");
    for (int64_t t; ts >> t;) stamps.push_back(t);
    std::vector<const io::ObservationFrame*> frames;
    for (const auto& f : obs.frames) {
      if (f.camera == id) frames.push_back(&f);
    }
    ASSERT_EQ(files.size(), stamps.size());
    ASSERT_EQ(files.size(), frames.size());
    EXPECT_LT(static_cast<int>(files.size()), o.NumFrames() + 1);
    for (size_t i = 0; i < files.size(); ++i) {
      const int frame = std::stoi(files[i].substr(6, 6));
      EXPECT_EQ(stamps[i], scene.ExposureUtime(static_cast<int>(k), frame) + o.clock_offsets_us[k]);
      EXPECT_EQ(frames[i]->utime, stamps[i]);
      if (i > 0) {
        EXPECT_GT(stamps[i], stamps[i - 1]);
      }
      const cv::Mat img = cv::imread((dir / id / files[i]).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(img.type(), CV_8U);
      ASSERT_EQ(img.cols, o.width);
      const auto dets = testing::Detect(img, 2.0);
      std::set<int> found;
      for (const auto& d : dets) {
        found.insert(d.id);
        for (int c = 0; c < 4; ++c) {
          const auto it = frames[i]->points.find(PointId(d.id, c));
          ASSERT_NE(it, frames[i]->points.end()) << "detected tag " << d.id << " corner " << c << " not in observations";
          const Eigen::Vector2d det = d.corners[c];  // both in rigrecon's (libapriltag's) pixel convention
          errors.push_back((det - it->second).norm());
          EXPECT_LT(errors.back(), 4.0) << files[i] << " tag " << d.id;  // a frame off would be ~10 px
        }
        ++checked_tags;
      }
      const Eigen::Isometry3d T = scene.PoseAt(scene.ExposureUtime(static_cast<int>(k), frame)).T_world_object();
      for (int tag : DetectableTags(scene, static_cast<int>(k), T, 25)) {
        EXPECT_TRUE(found.count(tag)) << files[i] << ": tag " << tag << " not detected";
      }
    }
  }
  ASSERT_GT(checked_tags, 100);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.1);
}

TEST(RigWriter, ObservationNoiseHasTheRequestedSigma) {
  SynthOptions o = Quick();
  const Scene scene = BuildScene(o);
  const auto dropped = DropPattern(scene);
  const io::Observations exact = MakeObservations(scene, dropped);
  SynthOptions on = o;
  on.observation_noise_px = 0.8;
  const io::Observations noisy = MakeObservations(BuildScene(on), dropped);
  ASSERT_EQ(exact.frames.size(), noisy.frames.size());
  double sum2 = 0, sum = 0;
  int n = 0;
  for (size_t i = 0; i < exact.frames.size(); ++i) {
    for (const auto& [id, uv] : exact.frames[i].points) {
      const Eigen::Vector2d d = noisy.frames[i].points.at(id) - uv;
      sum += d.x() + d.y();
      sum2 += d.squaredNorm();
      n += 2;
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.8, 0.05);
  EXPECT_NEAR(sum / n, 0.0, 0.05);
}

TEST(RigWriter, RigYamlPointsAtTheRenderedFiles) {
  SynthOptions o = Quick();
  o.clock_offsets_us = {0, 100, 200, 300};
  const fs::path dir = TempDir("yaml");
  WriteRig(o, dir.string(), /*images=*/false);
  const YAML::Node rig = YAML::LoadFile((dir / "rig.yaml").string());
  EXPECT_EQ(rig["tags"]["family"].as<std::string>(), "tag36h11");
  EXPECT_EQ(rig["tags"]["object_ids"].as<std::vector<int>>(), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(rig["tags"]["world_ids"].as<std::vector<int>>(), (std::vector<int>{10, 11}));
  EXPECT_EQ(rig["tags"]["reference_id"].as<int>(), 20);
  ASSERT_EQ(rig["cameras"].size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    const YAML::Node c = rig["cameras"][k];
    EXPECT_EQ(c["backend"].as<std::string>(), "images");
    EXPECT_TRUE(fs::is_directory(dir / c["source"].as<std::string>()));
    EXPECT_TRUE(fs::is_regular_file(dir / c["timestamps"].as<std::string>()));
    EXPECT_TRUE(fs::is_regular_file(dir / c["intrinsics"].as<std::string>()));
    EXPECT_EQ(c["clock_offset_us"].as<int64_t>(), o.clock_offsets_us[k]);
    EXPECT_EQ(c["rate"].as<std::string>(), "realtime");
  }
  EXPECT_EQ(rig["reconstruct"]["period_us"].as<int64_t>(), 100000);
  EXPECT_GE(rig["reconstruct"]["sync_tolerance_us"].as<int64_t>(), 100000);
  // Ground truth: the points of every tag, the reference tag, the object frames on the world clock.
  const io::GroundTruth gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  EXPECT_EQ(gt.object_points.size(), 25u);
  EXPECT_EQ(gt.world_points.size(), 15u);
  EXPECT_EQ(*gt.reference_tag, 20);
  EXPECT_EQ(static_cast<int>(gt.object_frames.size()), o.NumFrames());
  EXPECT_NEAR((gt.object_points.at("4:c") - Eigen::Vector3d(0, 0, o.box_height)).norm(), 0, 1e-12);
}

TEST(RigWriter, MkvVideoHoldsTheSameFramesLosslessly) {
  SynthOptions o = Quick();
  o.duration_s = 0.5;
  o.num_cameras = 1;
  o.video = "mkv";
  const fs::path dir = TempDir("video");
  WriteRig(o, dir.string());
  cv::VideoCapture cap((dir / "cam0.mkv").string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  int frames = 0;
  for (cv::Mat frame; cap.read(frame); ++frames) {
    cv::Mat grey = frame;
    if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%06d.png", frames);
    const cv::Mat png = cv::imread((dir / "cam0" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    EXPECT_EQ(cv::norm(grey, png, cv::NORM_INF), 0) << name;
  }
  EXPECT_EQ(frames, o.NumFrames());
}

TEST(SynthOptions, CheckRejectsBadOptions) {
  EXPECT_NO_THROW(PresetOptions("default").Check());
  EXPECT_THROW(PresetOptions("nope"), InputError);
  SynthOptions o = PresetOptions("small");
  o.fps = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = PresetOptions("small");
  o.clock_offsets_us = {1, 2};
  EXPECT_THROW(o.Check(), InputError);
  o = PresetOptions("small");
  o.first_world_tag_id = 3;  // overlaps the box's ids
  EXPECT_THROW(o.Check(), InputError);
  o = PresetOptions("small");
  o.family = "tag99h1";
  EXPECT_THROW(o.Check(), InputError);
  o = PresetOptions("small");
  o.drop_probability = 1;
  EXPECT_THROW(o.Check(), InputError);
  EXPECT_THROW(ParseMotionType("zigzag"), InputError);
}

}  // namespace
}  // namespace rigrecon::synth
