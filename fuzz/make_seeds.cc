// Writes the seed corpora of the fuzz harnesses from real messages and files: every lcm message type (the
// bus tests' sample messages), observations / ground truth JSON, a rig YAML, a small lcm-log, and images (a
// synthetic tag scene as PNG, baseline and progressive JPEG, and the golden photos of tests/data re-encoded
// small).   usage: make_seeds OUT_DIR SOURCE_DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bus/testing/sample_messages.h"
#include "camera/calibration_io.h"
#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/observations.h"

namespace fs = std::filesystem;
using namespace rigrecon;

namespace {

void Write(const fs::path& path, const std::vector<uint8_t>& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

template <class T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> b(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

template <class T>
void BusSeed(const fs::path& dir, uint8_t selector, const T& msg, const std::string& name) {
  std::vector<uint8_t> b = Encode(msg);
  b.insert(b.begin(), selector);
  Write(dir / name, b);
}

std::vector<uint8_t> Text(uint8_t selector, const std::string& s) {
  std::vector<uint8_t> b(s.begin(), s.end());
  b.insert(b.begin(), selector);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seeds OUT_DIR SOURCE_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path src = argv[2];
  const fs::path bus = out / "fuzz_bus";
  BusSeed(bus, 0, bus::testing::MakeFrame("cam0", 1'700'000'000'000'000, 3), "tag_frame");
  BusSeed(bus, 0, bus::testing::MakeFrame("cam1", 1'700'000'000'033'333, 0), "tag_frame_empty");
  BusSeed(bus, 1, bus::testing::MakeDetection(7, 10, 20), "tag_detection");
  BusSeed(bus, 2, bus::testing::MakeCaptureStatus(), "capture_status");
  BusSeed(bus, 3, bus::testing::MakePlanarMotion(), "planar_motion");
  BusSeed(bus, 4, bus::testing::MakeRefPlane(), "refplane");
  BusSeed(bus, 5, bus::testing::MakeView("cam0"), "refplane_view");
  BusSeed(bus, 6, bus::testing::MakeReconstructStatus(), "reconstruct_status");
  BusSeed(bus, 7, bus::testing::MakeAffineCamera("cam0"), "affine_camera");

  io::Observations obs;
  obs.cameras.push_back({"cam0", 640, 480, Eigen::Vector4d(500, 500, 320, 240), {}});
  obs.cameras.push_back({"cam1", 1280, 720, std::nullopt, {}});
  obs.frames.push_back({10, "cam0", {{"1:0", {1.5, 2.25}}, {"1:c", {3, 4}}}});
  obs.frames.push_back({20, "cam1", {{"2:3", {100.125, 7}}}});
  Write(out / "fuzz_json" / "observations", Text(0, io::ObservationsToJson(obs)));
  io::GroundTruth gt;
  gt.reference_tag = 20;
  gt.world_tag_ids = {20, 21};
  gt.object_tag_ids = {1, 2};
  gt.object_frames.push_back({});
  Write(out / "fuzz_json" / "groundtruth", Text(1, io::GroundTruthToJson(gt)));
  // Result files: the committed examples of docs/ when present, else minimal headers.
  Write(out / "fuzz_results" / "planar_result", Text(0, R"({"format":"rigrecon.planar_result/1","status":"OK"})"));
  Write(out / "fuzz_results" / "refplane_result", Text(1, R"({"format":"rigrecon.refplane_result/1","status":"OK"})"));

  // A rig as the writer spells it, and the same with flow style and comments (the loader's other paths).
  config::RigConfig cfg;
  cfg.name = "seed";
  cfg.tags.object_ids = {0, 1, 2};
  cfg.tags.world_ids = {10};
  cfg.tags.reference_id = 20;
  config::CameraConfig cam;
  cam.id = "cam0";
  cam.source = "/data/cam0";
  cam.clock_offset_us = -33333;
  cfg.cameras.push_back(cam);
  cam.id = "cam1";
  cam.backend = "v4l2";
  cam.source = "/dev/video3";
  cam.pixel_format = "MJPG";
  cfg.cameras.push_back(cam);
  const std::string back = config::RigConfigToYaml(cfg);
  const std::string rig = "# flow style\nrig: flow\ncameras: [{id: a, source: x, fps: 15, loop: true}]\n"
                          "detector: {quad_decimate: 1.5, nthreads: 2}\nreconstruct: {window: 40, step: 5}\n";
  Write(out / "fuzz_rig_yaml" / "rig", std::vector<uint8_t>(rig.begin(), rig.end()));
  Write(out / "fuzz_rig_yaml" / "rig_written", std::vector<uint8_t>(back.begin(), back.end()));

  {
    fs::create_directories(out / "fuzz_lcm_log");
    lcm::LogFile log((out / "fuzz_lcm_log" / "small.lcm").string(), "w");
    int64_t t = 1'700'000'000'000'000;
    for (int i = 0; i < 4; ++i) {
      tag_frame_t f = bus::testing::MakeFrame(i % 2 ? "cam1" : "cam0", t, 2);
      f.seq = i / 2;
      std::vector<uint8_t> b = Encode(f);
      const std::string channel = std::string("TAGS_") + f.camera_id;
      lcm::LogEvent ev{i, t, channel, static_cast<int32_t>(b.size()), b.data()};
      log.writeEvent(&ev);
      t += 16'667;
    }
    std::vector<uint8_t> b = Encode(bus::testing::MakeCaptureStatus());
    lcm::LogEvent ev{4, t, "CAPTURE_STATUS_cam0", static_cast<int32_t>(b.size()), b.data()};
    log.writeEvent(&ev);
  }

  {
    // Calibration files as the project's writers spell them (the same layouts OpenCV, ROS and Kalibr write),
    // and the docs' examples; the first byte picks the reader (fuzz_calibration.cc).
    const fs::path calib = out / "fuzz_calibration";
    fs::create_directories(calib);
    camera::CameraModel m;
    m.image_size = {640, 480};
    m.K = {410.5, 409.25, 320.5, 240.5};
    m.distortion = {camera::DistortionModel::kRadTan, {-0.3, 0.09, 0.001, -0.0005, -0.012}};
    const fs::path tmp = calib / "tmp.yaml";
    auto seed = [&](uint8_t selector, const std::string& name) {
      std::ifstream in(tmp, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      Write(calib / name, Text(selector, text));
    };
    camera::WriteOpenCvCalibration(m, tmp.string());
    seed(1, "opencv_radtan");
    camera::WriteRosCameraInfo(m, "cam0", tmp.string());
    seed(2, "ros_plumb_bob");
    camera::CameraModel fisheye = m;
    fisheye.distortion = {camera::DistortionModel::kEquidistant, {0.05, -0.01, 0.002, -0.0003}};
    camera::CameraModel radtan4 = m;
    radtan4.distortion.coeffs.resize(4);  // Kalibr's radtan: k1, k2, p1, p2
    camera::WriteKalibrCamchain({{"cam0", radtan4, std::nullopt, "/cam0/image_raw"},
                                 {"cam1", fisheye, Eigen::Matrix4d::Identity(), "/cam1/image_raw"}},
                                tmp.string());
    seed(3, "kalibr_camchain");
    seed(4, "kalibr_auto_cam1");
    camera::WriteOpenCvCalibration(fisheye, tmp.string());
    seed(0, "opencv_equidistant_auto");
    fs::remove(tmp);
    for (const char* name : {"cam0.yaml", "cam1.yaml", "cam2.yaml", "cam3.yaml"}) {
      std::ifstream in(src / "docs" / "examples" / name, std::ios::binary);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (!text.empty()) Write(calib / (std::string("docs_") + name), Text(0, text));
    }
  }

  const fs::path images = out / "fuzz_image";
  cv::Mat scene(48, 64, CV_8UC1, cv::Scalar(200));
  cv::rectangle(scene, {16, 12}, {48, 36}, cv::Scalar(0), cv::FILLED);
  cv::rectangle(scene, {24, 18}, {40, 30}, cv::Scalar(255), cv::FILLED);
  std::vector<uint8_t> b;
  cv::imencode(".png", scene, b);
  Write(images / "scene.png", b);
  cv::imencode(".jpg", scene, b);
  Write(images / "scene_grey.jpg", b);
  cv::imencode(".jpg", scene, b, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  Write(images / "scene_progressive.jpg", b);
  cv::Mat colour;
  cv::cvtColor(scene, colour, cv::COLOR_GRAY2BGR);
  cv::imencode(".jpg", colour, b, {cv::IMWRITE_JPEG_RST_INTERVAL, 2});
  Write(images / "scene_colour_restart.jpg", b);
  int golden = 0;
  for (const auto& e : fs::directory_iterator(src / "tests/data/apriltag-v3.4.0")) {
    if (e.path().extension() != ".jpg") continue;
    cv::Mat photo = cv::imread(e.path().string(), cv::IMREAD_COLOR);
    cv::Mat small;
    cv::resize(photo, small, {96, 72}, 0, 0, cv::INTER_AREA);
    cv::imencode(".jpg", small, b);
    Write(images / ("golden_small_" + std::to_string(golden++) + ".jpg"), b);
  }
  std::printf("make_seeds: wrote seeds to %s\n", out.c_str());
  return 0;
}
