// The capture daemon driven in-process on memq:// (STYLE.md: LCM tests in-process): images and video
// backends, pacing, loop, timestamps, every field of tag_frame_t and capture_status_t, bad input.
#include "capture/capture_daemon.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/file_sources.h"
#include "capture/image_decode.h"
#include "common/check.h"
#include "subprocess.h"
#include "tag_scene.h"

namespace rigrecon::capture {
namespace {

using testing::DefaultTags;
using testing::MakeTagScene;
using testing::PlacedTag;

struct Received {
  std::vector<rigrecon::tag_frame_t> frames;
  std::vector<rigrecon::capture_status_t> statuses;
};

class CaptureDaemonTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing::MakeTempDir("capture-daemon"); }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  // Writes n PNG frames with tags moving right by 4 px per frame; returns the truth per frame.
  std::vector<std::vector<PlacedTag>> WriteFrames(const std::string& sub, int n, int width = 640, int height = 480) {
    std::filesystem::create_directories(dir_ + "/" + sub);
    std::vector<std::vector<PlacedTag>> truth;
    for (int i = 0; i < n; ++i) {
      auto tags = DefaultTags(width, height, 4 * i);
      const cv::Mat image = MakeTagScene(width, height, &tags);
      char name[64];
      std::snprintf(name, sizeof name, "/frame_%04d.png", i);
      cv::imwrite(dir_ + "/" + sub + name, image);
      truth.push_back(tags);
    }
    return truth;
  }

  DaemonOptions Options(const std::string& source) {
    DaemonOptions o;
    o.camera_id = "cam0";
    o.source.backend = "images";
    o.source.source = source;
    o.source.rate = Rate::kMax;
    o.lcm_url = "memq://";
    o.once = true;
    o.status_period_s = 0.05;
    return o;
  }

  static void Subscribe(CaptureDaemon& daemon, Received* r) {
    daemon.Bus().Subscribe<rigrecon::tag_frame_t>(daemon.TagsChannel(),
        [r](const rigrecon::tag_frame_t& m, const bus::ReceiveInfo&) { r->frames.push_back(m); });
    daemon.Bus().Subscribe<rigrecon::capture_status_t>(daemon.StatusChannel(),
        [r](const rigrecon::capture_status_t& m, const bus::ReceiveInfo&) { r->statuses.push_back(m); });
  }

  std::string dir_;
};

// Detections agree with libapriltag run directly on the same image (bit-exact path) and with the drawn
// corners to within libapriltag's own bias on hard edges (< 1 px).
void ExpectFrameMatches(const rigrecon::tag_frame_t& f, const std::vector<PlacedTag>& truth, const cv::Mat& image) {
  TagDetector reference{DetectorOptions{}};
  const auto expected = reference.Detect(image);
  ASSERT_EQ(f.num_detections, static_cast<int>(expected.size()));
  ASSERT_EQ(f.detections.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto& d = f.detections[i];
    EXPECT_EQ(d.id, expected[i].id);
    EXPECT_EQ(d.hamming, expected[i].hamming);
    EXPECT_EQ(d.decision_margin, expected[i].decision_margin);
    EXPECT_EQ(d.utime, f.utime);
    EXPECT_EQ(d.seq, f.seq);
    EXPECT_DOUBLE_EQ(d.center[0], expected[i].center[0]);
    for (int k = 0; k < 4; ++k) {
      EXPECT_DOUBLE_EQ(d.corners[k][0], expected[i].corners[static_cast<std::size_t>(k)][0]);
      EXPECT_DOUBLE_EQ(d.corners[k][1], expected[i].corners[static_cast<std::size_t>(k)][1]);
    }
    auto t = std::find_if(truth.begin(), truth.end(), [&](const PlacedTag& p) { return p.id == d.id; });
    ASSERT_NE(t, truth.end()) << "unexpected id " << d.id;
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(d.corners[k][0], t->corners[static_cast<std::size_t>(k)][0], 1.0);
      EXPECT_NEAR(d.corners[k][1], t->corners[static_cast<std::size_t>(k)][1], 1.0);
    }
  }
}

TEST_F(CaptureDaemonTest, ImagesBackendPublishesEveryFrameAndFillsEveryStatusField) {
  const auto truth = WriteFrames("cam0", 5);
  CaptureDaemon daemon(Options(dir_ + "/cam0"));
  Received r;
  Subscribe(daemon, &r);
  EXPECT_EQ(daemon.TagsChannel(), "TAGS_cam0");
  EXPECT_EQ(daemon.StatusChannel(), "CAPTURE_STATUS_cam0");
  EXPECT_EQ(daemon.Run(), 0);
  daemon.DrainBus();
  ASSERT_EQ(r.frames.size(), 5u);
  const auto files = ListImageFiles(dir_ + "/cam0");
  for (int i = 0; i < 5; ++i) {
    const auto& f = r.frames[static_cast<std::size_t>(i)];
    EXPECT_EQ(f.seq, i);
    EXPECT_EQ(f.camera_id, "cam0");
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.height, 480);
    EXPECT_EQ(f.source, std::filesystem::path(files[static_cast<std::size_t>(i)]).filename().string());
    EXPECT_GT(f.detect_time_us, 0);
    EXPECT_GT(f.capture_utime, 0);
    if (i > 0) {
      EXPECT_NEAR(f.utime - r.frames[static_cast<std::size_t>(i - 1)].utime, 33333, 1);  // 30 fps default
    }
    ExpectFrameMatches(f, truth[static_cast<std::size_t>(i)], cv::imread(files[static_cast<std::size_t>(i)], cv::IMREAD_GRAYSCALE));
  }
  ASSERT_GE(r.statuses.size(), 2u);
  EXPECT_EQ(r.statuses.front().state, "starting");
  const auto& s = r.statuses.back();
  EXPECT_EQ(s.state, "finished");
  EXPECT_EQ(s.camera_id, "cam0");
  EXPECT_EQ(s.backend, "images");
  EXPECT_EQ(s.source, dir_ + "/cam0");
  EXPECT_EQ(s.frames, 5);
  EXPECT_EQ(s.published, 5);
  EXPECT_EQ(s.dropped, 0);
  EXPECT_EQ(s.errors, 0);
  EXPECT_EQ(s.reopens, 0);
  EXPECT_EQ(s.width, 640);
  EXPECT_EQ(s.height, 480);
  EXPECT_GT(s.detect_ms_p50, 0.0f);
  EXPECT_GE(s.detect_ms_p90, s.detect_ms_p50);
  EXPECT_GE(s.detect_ms_p99, s.detect_ms_p90);
  EXPECT_GT(s.latency_ms_p50, 0.0f);
  EXPECT_GE(s.latency_ms_p99, s.latency_ms_p50);
  EXPECT_EQ(s.last_error, "");
  EXPECT_EQ(s.last_error_utime, 0);
  for (std::size_t i = 1; i < r.statuses.size(); ++i) EXPECT_EQ(r.statuses[i].seq, r.statuses[i - 1].seq + 1);
}

TEST_F(CaptureDaemonTest, TimestampsFileGivesUtimesAndRealtimePacing) {
  WriteFrames("cam0", 5);
  {
    std::ofstream ts(dir_ + "/ts.txt");
    ts << "# utime per frame\n1000000\n1100000\n1200000\n1300000\n1400000\n";
  }
  DaemonOptions o = Options(dir_ + "/cam0");
  o.source.timestamps = dir_ + "/ts.txt";
  o.source.rate = Rate::kRealtime;
  CaptureDaemon daemon(o);
  Received r;
  Subscribe(daemon, &r);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(daemon.Run(), 0);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  daemon.DrainBus();
  ASSERT_EQ(r.frames.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(r.frames[static_cast<std::size_t>(i)].utime, 1000000 + 100000 * i);
  EXPECT_GE(elapsed, 0.39) << "4 intervals of 100 ms at the recorded rate";
  EXPECT_LT(elapsed, 1.5);
}

TEST_F(CaptureDaemonTest, LoopKeepsSeqAndUtimeIncreasingUntilStopped) {
  WriteFrames("cam0", 3);
  DaemonOptions o = Options(dir_ + "/cam0");
  o.source.loop = true;
  o.once = false;
  o.source.fps = 100;
  CaptureDaemon daemon(o);
  Received r;
  Subscribe(daemon, &r);
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    daemon.RequestStop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(daemon.Run(), 0);
  stopper.join();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.4);
  daemon.DrainBus();
  ASSERT_GE(r.frames.size(), 10u);
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    EXPECT_EQ(r.frames[i].seq, r.frames[i - 1].seq + 1);
    EXPECT_EQ(r.frames[i].utime - r.frames[i - 1].utime, 10000);
    EXPECT_EQ(r.frames[i].source, r.frames[i % 3].source);
  }
}

TEST_F(CaptureDaemonTest, BadImagesAreLoggedCountedAsDropsAndSkipped) {
  const auto truth = WriteFrames("cam0", 2);
  const std::string d = dir_ + "/cam0/";
  std::filesystem::rename(d + "frame_0001.png", d + "frame_0009.png");
  {
    std::ofstream(d + "frame_0002.png") << "this is not a PNG";
    std::ofstream(d + "frame_0003.jpg");  // empty
    std::mt19937 rng(7);
    std::ofstream garbage(d + "frame_0004.jpg", std::ios::binary);
    garbage.put(static_cast<char>(0xFF)).put(static_cast<char>(0xD8)).put(static_cast<char>(0xFF));
    for (int i = 0; i < 5000; ++i) garbage.put(static_cast<char>(rng() & 0xFF));
  }
  {
    // A truncated baseline JPEG and a truncated PNG: cut in half.
    std::vector<uint8_t> jpg, png;
    const cv::Mat image = cv::imread(d + "frame_0000.png", cv::IMREAD_GRAYSCALE);
    cv::imencode(".jpg", image, jpg);
    cv::imencode(".png", image, png);
    std::ofstream(d + "frame_0005.jpg", std::ios::binary).write(reinterpret_cast<const char*>(jpg.data()),
                                                              static_cast<std::streamsize>(jpg.size() / 2));
    std::ofstream(d + "frame_0006.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()),
                                                              static_cast<std::streamsize>(png.size() / 2));
    std::filesystem::create_symlink(d + "does-not-exist.png", d + "frame_0007.png");
  }
  CaptureDaemon daemon(Options(dir_ + "/cam0"));
  Received r;
  Subscribe(daemon, &r);
  EXPECT_EQ(daemon.Run(), 0);
  daemon.DrainBus();
  // Good frames at seq 0 and 7; seq 1..6 are the bad files (gaps a subscriber sees as drops).
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[0].seq, 0);
  EXPECT_EQ(r.frames[1].seq, 7);
  EXPECT_EQ(r.frames[1].source, "frame_0009.png");
  EXPECT_EQ(r.frames[1].num_detections, 3);
  const auto& s = r.statuses.back();
  EXPECT_EQ(s.state, "finished");
  EXPECT_EQ(s.frames, 2);
  EXPECT_EQ(s.dropped, 6);
  EXPECT_EQ(s.errors, 6);
  EXPECT_NE(s.last_error.find("frame_0007.png"), std::string::npos) << s.last_error;
  EXPECT_GT(s.last_error_utime, 0);
}

TEST_F(CaptureDaemonTest, DecodeErrorsNameTheFileAndTheReason) {
  WriteFrames("cam0", 1);
  const cv::Mat image = cv::imread(dir_ + "/cam0/frame_0000.png", cv::IMREAD_GRAYSCALE);
  std::vector<uint8_t> jpg;
  cv::imencode(".jpg", image, jpg);
  jpg.resize(jpg.size() / 2);
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(DecodeImageBuffer(jpg, "half.jpg", &out, &error));
  EXPECT_NE(error.find("half.jpg"), std::string::npos);
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
  // Progressive JPEG: pjpeg cannot, OpenCV can.
  std::vector<uint8_t> progressive;
  cv::imencode(".jpg", image, progressive, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  EXPECT_TRUE(DecodeImageBuffer(progressive, "progressive.jpg", &out, &error)) << error;
  EXPECT_EQ(out.cols, image.cols);
  EXPECT_EQ(out.rows, image.rows);
}

TEST_F(CaptureDaemonTest, RawFrameConversions) {
  auto tags = DefaultTags(64, 48);
  cv::Mat gray(48, 64, CV_8UC1);
  cv::randu(gray, 0, 256);
  std::vector<uint8_t> yuyv(64 * 48 * 2);
  for (int r = 0; r < 48; ++r) {
    for (int c = 0; c < 64; ++c) {
      yuyv[static_cast<std::size_t>(2 * (r * 64 + c))] = gray.at<uint8_t>(r, c);
      yuyv[static_cast<std::size_t>(2 * (r * 64 + c) + 1)] = static_cast<uint8_t>(c);
    }
  }
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(ConvertRawFrame(PixelFormat::kYuyv, yuyv.data(), yuyv.size(), 64, 48, 128, &out, &error));
  EXPECT_EQ(cv::norm(out, gray, cv::NORM_INF), 0.0);
  ASSERT_TRUE(ConvertRawFrame(PixelFormat::kGrey, gray.data, 64 * 48, 64, 48, 64, &out, &error));
  EXPECT_EQ(cv::norm(out, gray, cv::NORM_INF), 0.0);
  EXPECT_FALSE(ConvertRawFrame(PixelFormat::kYuyv, yuyv.data(), yuyv.size() - 1, 64, 48, 128, &out, &error));
  EXPECT_NE(error.find("short YUYV"), std::string::npos);
  EXPECT_FALSE(ConvertRawFrame(PixelFormat::kMjpeg, yuyv.data(), 100, 64, 48, 0, &out, &error));
  EXPECT_THROW(ParsePixelFormat("RGB3"), InputError);
  EXPECT_EQ(ParsePixelFormat("mjpeg"), PixelFormat::kMjpeg);
}

TEST_F(CaptureDaemonTest, VideoBackendPlaysEveryFrameAndReportsTruncation) {
  const std::string video = dir_ + "/cam0.avi";
  {
    cv::VideoWriter writer(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(640, 480), false);
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 12; ++i) {
      auto tags = DefaultTags(640, 480, 4 * i);
      writer.write(MakeTagScene(640, 480, &tags));
    }
  }
  DaemonOptions o = Options(video);
  o.source.backend = "video";
  {
    CaptureDaemon daemon(o);
    Received r;
    Subscribe(daemon, &r);
    EXPECT_EQ(daemon.Run(), 0);
    daemon.DrainBus();
    ASSERT_EQ(r.frames.size(), 12u);
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      EXPECT_EQ(r.frames[i].source, "video:" + std::to_string(i));
      EXPECT_EQ(r.frames[i].num_detections, 3) << i;
      if (i > 0) {
        EXPECT_EQ(r.frames[i].utime - r.frames[i - 1].utime, 40000);  // the file rate, 25 fps
      }
    }
    EXPECT_EQ(r.statuses.back().errors, 0);
  }
  // Truncated copy: fewer frames, an error naming the truncation, exit 0.
  const std::string cut = dir_ + "/cut.avi";
  {
    const std::string bytes = testing::ReadFile(video);
    std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 6 / 10));
  }
  o.source.source = cut;
  CaptureDaemon daemon(o);
  Received r;
  Subscribe(daemon, &r);
  EXPECT_EQ(daemon.Run(), 0);
  daemon.DrainBus();
  EXPECT_GT(r.frames.size(), 0u);
  EXPECT_LT(r.frames.size(), 12u);
  EXPECT_NE(r.statuses.back().last_error.find("truncated"), std::string::npos) << r.statuses.back().last_error;
}

TEST_F(CaptureDaemonTest, BadConfigurationThrowsInputError) {
  WriteFrames("cam0", 1);
  auto expect_bad = [&](const std::function<void(DaemonOptions&)>& edit) {
    DaemonOptions o = Options(dir_ + "/cam0");
    edit(o);
    EXPECT_THROW(CaptureDaemon{o}, InputError);
  };
  expect_bad([&](DaemonOptions& o) { o.source.source = dir_ + "/missing"; });
  expect_bad([&](DaemonOptions& o) { o.source.source = dir_ + "/cam0/*.tiff"; });
  expect_bad([](DaemonOptions& o) { o.camera_id = "cam 0"; });
  expect_bad([](DaemonOptions& o) { o.camera_id = ""; });
  expect_bad([](DaemonOptions& o) { o.detector.family = "tag99h99"; });
  expect_bad([](DaemonOptions& o) { o.detector.quad_decimate = 0.5; });
  expect_bad([](DaemonOptions& o) { o.detector.nthreads = 0; });
  expect_bad([](DaemonOptions& o) { o.detector.max_hamming = 4; });
  expect_bad([](DaemonOptions& o) { o.source.backend = "gstreamer"; });
  expect_bad([](DaemonOptions& o) { o.status_period_s = 0; });
  expect_bad([](DaemonOptions& o) { o.lcm_url = "bogus://"; });
  expect_bad([](DaemonOptions& o) { o.json_out = "/nonexistent-dir/x.jsonl"; });
  expect_bad([](DaemonOptions& o) {
    o.source.backend = "v4l2";
    o.source.source = "/dev/video9";
    o.source.pixel_format = "RGB3";
  });
  expect_bad([&](DaemonOptions& o) {
    std::ofstream(dir_ + "/ts.txt") << "1\n2\n";  // 2 timestamps for 1 image
    o.source.timestamps = dir_ + "/ts.txt";
  });
  expect_bad([&](DaemonOptions& o) {
    std::ofstream(dir_ + "/ts2.txt") << "abc\n";
    o.source.timestamps = dir_ + "/ts2.txt";
  });
  expect_bad([](DaemonOptions& o) {
    o.source.backend = "video";
    o.source.source = "/nonexistent.avi";
  });
}

TEST_F(CaptureDaemonTest, DetectorFiltersByHammingAndMargin) {
  cv::Mat image = cv::imread(std::string(RIGRECON_SOURCE_DIR) + "/tests/data/apriltag-v3.4.0/34085369442_304b6bafd9_c.jpg",
                             cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  DetectorOptions o;
  o.max_hamming = 2;
  const auto all = TagDetector(o).Detect(image);
  o.max_hamming = 0;
  const auto exact = TagDetector(o).Detect(image);
  const auto n_exact = std::count_if(all.begin(), all.end(), [](const TagDetection& d) { return d.hamming == 0; });
  EXPECT_EQ(static_cast<long>(exact.size()), n_exact);
  EXPECT_LT(exact.size(), all.size());
  o.max_hamming = 2;
  std::vector<float> margins;
  for (const auto& d : all) margins.push_back(d.decision_margin);
  std::sort(margins.begin(), margins.end());
  o.min_decision_margin = margins[margins.size() / 2];
  const auto strong = TagDetector(o).Detect(image);
  for (const auto& d : strong) EXPECT_GE(d.decision_margin, o.min_decision_margin);
  EXPECT_EQ(strong.size(), static_cast<std::size_t>(std::count_if(margins.begin(), margins.end(), [&](float m) {
              return m >= o.min_decision_margin;
            })));
}

}  // namespace
}  // namespace rigrecon::capture
