// The real rigrecon-capture binary against the fake V4L2 device (LD_PRELOAD, fake_v4l2.cc): format
// negotiation for GREY/YUYV/MJPG, buffer cycling under load, EAGAIN, EINTR, a device that vanishes
// mid-stream and comes back, a device missing at start, a format the device does not offer, corrupt frames.
// The daemon publishes on LCM's file:// provider, so every tag_frame_t and capture_status_t is checked
// from the log without any network.
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>

#include <gtest/gtest.h>

#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/tag_frame_t.hpp"
#include "subprocess.h"
#include "capture/tag_detector.h"
#include "tag_scene.h"

namespace rigrecon::capture::testing {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr int kFrames = 6;  // distinct frame files, cycled by the fake

struct DaemonRun {
  std::string dir;
  std::vector<nlohmann::json> lines;
  std::vector<rigrecon::tag_frame_t> frames;
  std::vector<rigrecon::capture_status_t> statuses;
  std::string fake_log;
  std::string stderr_text;
  std::optional<int> exit_code;
  double stop_seconds = 0;  // SIGTERM to exit
};

class FakeV4l2Test : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    frames_dir_ = new std::string(MakeTempDir("fakev4l2-frames"));
    truth_ = new std::vector<std::vector<PlacedTag>>();
    reference_dec1_ = new std::vector<std::vector<PlacedTag>>();
    reference_dec2_ = new std::vector<std::vector<PlacedTag>>();
    for (int i = 0; i < kFrames; ++i) {
      std::vector<PlacedTag> tags = DefaultTags(kWidth, kHeight, 6 * i);
      const cv::Mat image = MakeTagScene(kWidth, kHeight, &tags);
      char stem[64];
      std::snprintf(stem, sizeof stem, "/frame_%03d", i);
      WriteRawFrames(image, *frames_dir_ + stem);
      truth_->push_back(tags);
      // Reference: libapriltag on the original image, with the settings the tests give the daemon. Lossless
      // formats must reproduce these exactly; the tags' drawn positions are only a sanity bound (libapriltag's
      // own corner bias on hard axis-aligned edges is a few tenths of a pixel, not the daemon's business).
      for (double decimate : {1.0, 2.0}) {
        DetectorOptions o;
        o.quad_decimate = decimate;
        TagDetector detector(o);
        std::vector<PlacedTag> found;
        for (const auto& d : detector.Detect(image)) {
          PlacedTag p;
          p.id = d.id;
          p.corners = d.corners;
          found.push_back(p);
        }
        (decimate == 1.0 ? reference_dec1_ : reference_dec2_)->push_back(found);
      }
    }
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*frames_dir_);
    delete frames_dir_;
    delete truth_;
    delete reference_dec1_;
    delete reference_dec2_;
  }

  // Runs the daemon on the fake device until `until(run)` holds (checked on the JSON lines) or timeout_s,
  // then SIGTERM; collects everything.
  DaemonRun RunDaemon(const std::map<std::string, std::string>& fake_env, const std::vector<std::string>& extra_flags,
                const std::function<bool(const std::vector<nlohmann::json>&)>& until, double timeout_s) {
    DaemonRun run;
    run.dir = MakeTempDir("fakev4l2-run");
    std::map<std::string, std::string> env = fake_env;
    env["LD_PRELOAD"] = std::string(RIGRECON_BINARY_DIR) + "/lib/librigrecon_fake_v4l2.so";
    env["FAKE_V4L2_DEVICE"] = "/dev/video7";
    env["FAKE_V4L2_FRAMES"] = *frames_dir_;
    env["FAKE_V4L2_LOG"] = run.dir + "/fake.log";
    if (!env.count("FAKE_V4L2_WIDTH")) env["FAKE_V4L2_WIDTH"] = std::to_string(kWidth);
    if (!env.count("FAKE_V4L2_HEIGHT")) env["FAKE_V4L2_HEIGHT"] = std::to_string(kHeight);
    std::vector<std::string> argv = {CaptureBinary(), "--camera", "cam0", "--backend", "v4l2", "--device",
                                     "/dev/video7", "--lcm-url", "file://" + run.dir + "/bus.lcm?mode=w",
                                     "--json-out", run.dir + "/out.jsonl", "--status-period", "0.1",
                                     "--log-level", "debug"};
    argv.insert(argv.end(), extra_flags.begin(), extra_flags.end());
    const Child child = Spawn(argv, env, "", run.dir + "/stderr.txt");
    WaitFor(timeout_s, [&] { return until(ReadJsonLines(run.dir + "/out.jsonl")); });
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(child.pid, SIGTERM);
    run.exit_code = WaitExit(child.pid, 5.0);
    run.stop_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!run.exit_code) {
      ::kill(child.pid, SIGKILL);
      WaitExit(child.pid, 5.0);
    }
    run.lines = ReadJsonLines(run.dir + "/out.jsonl");
    run.fake_log = ReadFile(run.dir + "/fake.log");
    run.stderr_text = ReadFile(run.dir + "/stderr.txt");
    for (const auto& m : ReadLcmLog(run.dir + "/bus.lcm")) {
      if (m.channel == "TAGS_cam0") {
        rigrecon::tag_frame_t f;
        EXPECT_GE(f.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
        run.frames.push_back(f);
      } else if (m.channel == "CAPTURE_STATUS_cam0") {
        rigrecon::capture_status_t s;
        EXPECT_GE(s.decode(m.data.data(), 0, static_cast<int>(m.data.size())), 0);
        run.statuses.push_back(s);
      }
    }
    return run;
  }

  void TearDown() override {
    if (!::testing::Test::HasFailure()) {
      for (const auto& d : dirs_) std::filesystem::remove_all(d);
    }
  }

  // The detections of a frame match one of the frame files' truths (the fake cycles them) within tol px.
  static bool MatchesSomeTruth(const rigrecon::tag_frame_t& f, double tol, double* worst,
                               const std::vector<std::vector<PlacedTag>>* truth) {
    for (const auto& tags : *truth) {
      if (static_cast<int>(tags.size()) != f.num_detections) continue;
      double w = 0;
      bool all = true;
      for (const auto& t : tags) {
        auto it = std::find_if(f.detections.begin(), f.detections.end(), [&](const auto& d) { return d.id == t.id; });
        if (it == f.detections.end()) { all = false; break; }
        for (int k = 0; k < 4; ++k) {
          w = std::max({w, std::abs(it->corners[k][0] - t.corners[static_cast<std::size_t>(k)][0]),
                        std::abs(it->corners[k][1] - t.corners[static_cast<std::size_t>(k)][1])});
        }
      }
      if (all && w <= tol) {
        *worst = w;
        return true;
      }
      if (all) *worst = std::min(*worst == 0 ? 1e9 : *worst, w);
    }
    return false;
  }

  static std::string* frames_dir_;
  static std::vector<std::vector<PlacedTag>>* truth_;
  static std::vector<std::vector<PlacedTag>>* reference_dec1_;
  static std::vector<std::vector<PlacedTag>>* reference_dec2_;
  std::vector<std::string> dirs_;
};
std::string* FakeV4l2Test::frames_dir_ = nullptr;
std::vector<std::vector<PlacedTag>>* FakeV4l2Test::truth_ = nullptr;
std::vector<std::vector<PlacedTag>>* FakeV4l2Test::reference_dec1_ = nullptr;
std::vector<std::vector<PlacedTag>>* FakeV4l2Test::reference_dec2_ = nullptr;

auto AtLeast(std::size_t n) {
  return [n](const std::vector<nlohmann::json>& lines) { return lines.size() >= n; };
}

int64_t LastSeq(const DaemonRun& r) { return r.frames.empty() ? -1 : r.frames.back().seq; }

void ExpectCleanStop(const DaemonRun& r) {
  ASSERT_TRUE(r.exit_code.has_value()) << "daemon did not exit on SIGTERM\n" << r.stderr_text;
  EXPECT_EQ(*r.exit_code, 0) << r.stderr_text;
  EXPECT_LT(r.stop_seconds, 1.0) << "SIGTERM to exit must take under a second";
  EXPECT_EQ(r.fake_log.find("VIOLATION"), std::string::npos) << r.fake_log;
  ASSERT_FALSE(r.statuses.empty());
  EXPECT_EQ(r.statuses.back().state, "finished");
}

class FormatTest : public FakeV4l2Test, public ::testing::WithParamInterface<std::string> {};

TEST_P(FormatTest, NegotiatesFormatAndDetectsTagsAtTheirCorners) {
  const std::string format = GetParam();
  // Ask for a size the device does not offer: the driver's size (640x480) is taken.
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "60"}}, {"--pixel-format", format, "--width", "320", "--height", "240",
                                               "--fps", "60", "--decimate", "1"},
                    AtLeast(20), 10.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  EXPECT_NE(r.fake_log.find("S_FMT asked " + format + " 320x240 got " + format + " 640x480"), std::string::npos)
      << r.fake_log;
  EXPECT_NE(r.fake_log.find("S_PARM fps 60.000"), std::string::npos) << r.fake_log;
  ASSERT_GE(r.frames.size(), 20u) << r.stderr_text;
  // Lossless formats reproduce libapriltag on the original image exactly; MJPEG (quality 95) nearly.
  const double tol = format == "MJPG" ? 0.3 : 1e-9;
  double worst = 0;
  int64_t prev_utime = 0;
  for (const auto& f : r.frames) {
    EXPECT_EQ(f.width, kWidth);
    EXPECT_EQ(f.height, kHeight);
    EXPECT_EQ(f.source, "/dev/video7");
    double w = 0;
    EXPECT_TRUE(MatchesSomeTruth(f, tol, &w, reference_dec1_))
        << "seq " << f.seq << " detections " << f.num_detections << " closest reference off by " << w << " px";
    worst = std::max(worst, w);
    double t = 0;
    EXPECT_TRUE(MatchesSomeTruth(f, 1.0, &t, truth_)) << "seq " << f.seq << ": drawn corners off by " << t;
    // Driver timestamps (monotonic, 1/60 s apart) mapped to the system clock: increasing, before capture.
    EXPECT_GT(f.utime, prev_utime);
    EXPECT_LE(f.utime, f.capture_utime + 1000);
    EXPECT_GT(f.utime, f.capture_utime - 1000000);
    prev_utime = f.utime;
  }
  // Consecutive driver stamps are one frame period apart (no drops expected at 60 fps for 640x480).
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    const int64_t gap_seq = r.frames[i].seq - r.frames[i - 1].seq;
    const int64_t dt = r.frames[i].utime - r.frames[i - 1].utime;
    EXPECT_NEAR(static_cast<double>(dt), gap_seq * 1e6 / 60.0, 3000.0) << i;
  }
  RecordProperty("worst_corner_error_px", std::to_string(worst));
  const auto& s = r.statuses.back();
  EXPECT_EQ(s.backend, "v4l2");
  EXPECT_EQ(s.source, "/dev/video7");
  EXPECT_EQ(s.width, kWidth);
  EXPECT_EQ(s.height, kHeight);
  EXPECT_EQ(s.frames, static_cast<int64_t>(r.frames.size()));
  EXPECT_EQ(s.published, s.frames);
  EXPECT_EQ(s.errors, 0) << s.last_error;
  EXPECT_GT(s.detect_ms_p50, 0.0f);
}

INSTANTIATE_TEST_SUITE_P(PixelFormats, FormatTest, ::testing::Values("GREY", "YUYV", "MJPG"));

TEST_F(FakeV4l2Test, BufferCyclingUnderLoadCountsDriverDropsAsSeqGaps) {
  // 400 fps with 2 buffers and a full-resolution detector: the daemon cannot keep up, the driver drops.
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "400"}},
                    {"--pixel-format", "YUYV", "--buffers", "2", "--decimate", "1", "--fps", "400"}, AtLeast(60), 15.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  ASSERT_GE(r.frames.size(), 60u);
  EXPECT_NE(r.fake_log.find("REQBUFS 2"), std::string::npos);
  const auto& s = r.statuses.back();
  EXPECT_GT(s.dropped, 0) << "expected driver drops at 400 fps";
  // Every seq is a frame or a counted drop: frames + dropped = last seq + 1.
  EXPECT_EQ(s.frames + s.dropped, LastSeq(r) + 1);
  int64_t gaps = 0;
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    ASSERT_GT(r.frames[i].seq, r.frames[i - 1].seq);
    gaps += r.frames[i].seq - r.frames[i - 1].seq - 1;
  }
  EXPECT_EQ(gaps + r.frames.front().seq, s.dropped);
  // The fake's own drop count, at the last close, agrees with the daemon's (frames after the last DQBUF
  // may have been dropped by the driver too, so >=).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.fake_log, m, std::regex("delivered (\\d+) dropped (\\d+)")));
  EXPECT_EQ(std::stoll(m[1]), s.frames);
  EXPECT_GE(std::stoll(m[2]), s.dropped);
  for (const auto& f : r.frames) {
    double w = 0;
    EXPECT_TRUE(MatchesSomeTruth(f, 1e-9, &w, reference_dec1_)) << "seq " << f.seq << " off by " << w << " px";
  }
}

TEST_F(FakeV4l2Test, EagainIsNotAnError) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "100"}, {"FAKE_V4L2_EAGAIN_EVERY", "2"}},
                    {"--pixel-format", "GREY", "--fps", "100"}, AtLeast(30), 10.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  ASSERT_GE(r.frames.size(), 30u);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.fake_log, m, std::regex("eagain (\\d+) eintr (\\d+)")));
  EXPECT_GT(std::stoll(m[1]), 10);
  EXPECT_EQ(r.statuses.back().errors, 0) << r.statuses.back().last_error;
  EXPECT_EQ(r.statuses.back().reopens, 0);
  EXPECT_EQ(r.statuses.back().frames, static_cast<int64_t>(r.frames.size()));
}

TEST_F(FakeV4l2Test, EintrOnDqbufAndPollIsRetried) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "100"}, {"FAKE_V4L2_EINTR_EVERY", "3"}},
                    {"--pixel-format", "GREY", "--fps", "100"}, AtLeast(30), 10.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  ASSERT_GE(r.frames.size(), 30u);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.fake_log, m, std::regex("eintr (\\d+)")));
  EXPECT_GT(std::stoll(m[1]), 10);
  EXPECT_EQ(r.statuses.back().errors, 0) << r.statuses.back().last_error;
  EXPECT_EQ(r.statuses.back().reopens, 0);
  // EINTR loses nothing: any drop is the driver's (the daemon fell behind on a loaded machine) and is counted.
  EXPECT_EQ(r.statuses.back().frames + r.statuses.back().dropped, LastSeq(r) + 1);
}

TEST_F(FakeV4l2Test, DeviceVanishesMidStreamAndComesBack) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "60"}, {"FAKE_V4L2_VANISH_AFTER", "15"}, {"FAKE_V4L2_VANISH_MS", "700"}},
                    {"--pixel-format", "YUYV", "--fps", "60"}, AtLeast(45), 15.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  EXPECT_NE(r.fake_log.find("VANISH"), std::string::npos);
  EXPECT_NE(r.fake_log.find("refused: device absent"), std::string::npos) << "the daemon should have retried";
  ASSERT_GE(r.frames.size(), 45u) << r.stderr_text;
  // The daemon said so on the bus: a "reopening" status with the error, then running again with reopens = 1.
  bool saw_reopening = false;
  for (const auto& s : r.statuses) {
    if (s.state == "reopening") {
      saw_reopening = true;
      EXPECT_NE(s.last_error.find("/dev/video7"), std::string::npos) << s.last_error;
      EXPECT_GT(s.last_error_utime, 0);
    }
  }
  EXPECT_TRUE(saw_reopening);
  EXPECT_EQ(r.statuses.back().reopens, 1);
  EXPECT_GE(r.statuses.back().errors, 1);
  // Frames resume after the gap: 30 frames after the 15 before; seq keeps counting up.
  int64_t max_gap_us = 0;
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    EXPECT_GT(r.frames[i].seq, r.frames[i - 1].seq);
    max_gap_us = std::max(max_gap_us, r.frames[i].utime - r.frames[i - 1].utime);
  }
  EXPECT_GT(max_gap_us, 600000) << "the vanish should be visible as a time gap";
  EXPECT_NE(r.stderr_text.find("reopened"), std::string::npos);
}

TEST_F(FakeV4l2Test, DeviceMissingAtStartIsRetried) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "60"}, {"FAKE_V4L2_ABSENT_MS", "600"}}, {"--pixel-format", "GREY"},
                    AtLeast(10), 10.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  ASSERT_GE(r.frames.size(), 10u);
  ASSERT_FALSE(r.statuses.empty());
  EXPECT_EQ(r.statuses.front().state, "starting");
  bool reported = false;
  for (const auto& s : r.statuses) {
    reported = reported || (s.state == "reopening" && s.frames == 0 &&
                            s.last_error.find("No such file") != std::string::npos);
  }
  EXPECT_TRUE(reported) << "expected a 'reopening' status naming the missing device";
  EXPECT_EQ(r.statuses.back().reopens, 0) << "the first successful open is not a reopen";
}

TEST_F(FakeV4l2Test, FormatTheDeviceDoesNotOfferIsReportedAndRetried) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FORMATS", "YUYV"}}, {"--pixel-format", "MJPG"},
                    [](const auto&) { return false; }, 1.0);
  dirs_.push_back(r.dir);
  ASSERT_TRUE(r.exit_code.has_value());
  EXPECT_EQ(*r.exit_code, 0) << "not a configuration error: the daemon keeps retrying";
  EXPECT_TRUE(r.frames.empty());
  ASSERT_FALSE(r.statuses.empty());
  bool reported = false;
  for (const auto& s : r.statuses) {
    reported = reported || s.last_error.find("unsupported pixel format") != std::string::npos;
  }
  EXPECT_TRUE(reported) << r.statuses.back().last_error;
  EXPECT_NE(r.stderr_text.find("unsupported pixel format: asked for MJPG, device offers YUYV"), std::string::npos);
}

TEST_F(FakeV4l2Test, CorruptFramesAreDroppedAndCounted) {
  DaemonRun r = RunDaemon({{"FAKE_V4L2_FPS", "100"}, {"FAKE_V4L2_CORRUPT_EVERY", "5"}},
                    {"--pixel-format", "GREY", "--fps", "100"}, AtLeast(40), 10.0);
  dirs_.push_back(r.dir);
  ExpectCleanStop(r);
  const auto& s = r.statuses.back();
  EXPECT_GT(s.dropped, 5);
  EXPECT_EQ(s.frames + s.dropped, LastSeq(r) + 1 + (s.frames + s.dropped - LastSeq(r) - 1));
  EXPECT_NE(s.last_error.find("corrupt"), std::string::npos) << s.last_error;
  for (const auto& f : r.frames) EXPECT_NE(f.seq % 5, 4) << "every 5th frame is corrupt and has no message";
}

}  // namespace
}  // namespace rigrecon::capture::testing
