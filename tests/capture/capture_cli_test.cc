// The rigrecon-capture binary: the golden AprilTag photos through the exact documented invocation, --config,
// --help, exit codes for bad configuration, signals (SIGTERM within a second, SIGHUP reopens --json-out),
// and stdout kept clean for --json-out -.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "subprocess.h"
#include "tag_scene.h"

namespace rigrecon::capture::testing {
namespace {

const std::string kGoldenDir = std::string(RIGRECON_SOURCE_DIR) + "/tests/data/apriltag-v3.4.0";

struct Expected {
  int id;
  std::array<std::array<double, 2>, 4> corners;
};

// `index, id, (x0 y0), (x1 y1), (x2 y2), (x3 y3)` per line (README).
std::vector<Expected> ReadExpected(const std::string& path) {
  std::vector<Expected> out;
  std::ifstream in(path);
  std::string line;
  const std::regex number("-?[0-9]+(\\.[0-9]+)?");
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), number); it != std::sregex_iterator(); ++it) {
      v.push_back(std::stod(it->str()));
    }
    if (v.size() != 10) continue;
    Expected e;
    e.id = static_cast<int>(v[1]);
    for (int k = 0; k < 4; ++k) e.corners[static_cast<std::size_t>(k)] = {v[2 + 2 * k], v[3 + 2 * k]};
    out.push_back(e);
  }
  return out;
}

class CaptureCliTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = MakeTempDir("capture-cli"); }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  void WriteFrames(const std::string& sub, int n) {
    std::filesystem::create_directories(dir_ + "/" + sub);
    for (int i = 0; i < n; ++i) {
      auto tags = DefaultTags(320, 240, 2 * i);
      char name[64];
      std::snprintf(name, sizeof name, "/f%03d.png", i);
      cv::imwrite(dir_ + "/" + sub + name, MakeTagScene(320, 240, &tags));
    }
  }
  int Capture(std::vector<std::string> args, const std::string& stdout_path = "") {
    args.insert(args.begin(), CaptureBinary());
    return RunToExit(args, {}, 60.0, stdout_path, dir_ + "/stderr.txt");
  }
  std::string dir_;
};

TEST_F(CaptureCliTest, GoldenPhotosGiveExactlyTheExpectedDetections) {
  // The README's settings: libapriltag's defaults, which decode up to 2 corrected bits (--max-hamming 2).
  const std::string out = dir_ + "/golden.jsonl";
  ASSERT_EQ(Capture({"--camera", "cam0", "--backend", "images", "--source", kGoldenDir, "--rate", "max", "--once",
                     "--lcm-url", "memq://", "--json-out", out, "--family", "tag36h11", "--decimate", "2", "--sigma",
                     "0", "--refine-edges", "1", "--sharpening", "0.25", "--threads", "1", "--max-hamming", "2"}),
            0)
      << ReadFile(dir_ + "/stderr.txt");
  const auto lines = ReadJsonLines(out);
  ASSERT_EQ(lines.size(), 3u);
  const std::vector<std::pair<std::string, std::size_t>> files = {
      {"33369213973_9d9bb4cc96_c", 9}, {"34085369442_304b6bafd9_c", 18}, {"34139872896_defdb2f8d9_c", 7}};
  double worst = 0;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const auto& line = lines[f];
    EXPECT_EQ(line["camera"], "cam0");
    EXPECT_EQ(line["seq"], static_cast<int>(f));
    EXPECT_EQ(line["source"], files[f].first + ".jpg");
    const auto expected = ReadExpected(kGoldenDir + "/" + files[f].first + ".txt");
    ASSERT_EQ(expected.size(), files[f].second);
    const auto& got = line["detections"];
    ASSERT_EQ(got.size(), expected.size()) << files[f].first;
    // One-to-one: each expected detection has its own detection with every corner (in order) within 0.2 px.
    std::vector<bool> used(got.size(), false);
    for (const auto& e : expected) {
      int best = -1;
      double best_err = 1e9;
      for (std::size_t g = 0; g < got.size(); ++g) {
        if (used[g] || got[g]["id"] != e.id) continue;
        double err = 0;
        for (int k = 0; k < 4; ++k) {
          for (int c = 0; c < 2; ++c) {
            err = std::max(err, std::abs(got[g]["corners"][static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]
                                             .get<double>() -
                                         e.corners[static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]));
          }
        }
        if (err < best_err) {
          best_err = err;
          best = static_cast<int>(g);
        }
      }
      ASSERT_GE(best, 0);
      EXPECT_LE(best_err, 0.2) << files[f].first << " id " << e.id;
      used[static_cast<std::size_t>(best)] = true;
      worst = std::max(worst, best_err);
      const auto& d = got[static_cast<std::size_t>(best)];
      EXPECT_LE(d["hamming"].get<int>(), 2);
      EXPECT_GT(d["margin"].get<double>(), 0.0);
      EXPECT_EQ(d["center"].size(), 2u);
    }
  }
  // With libapriltag's own JPEG decoder the corners are the expected ones to their 4 printed decimals.
  EXPECT_LE(worst, 5.1e-5);
  RecordProperty("worst_corner_error_px", std::to_string(worst));
}

TEST_F(CaptureCliTest, JsonToStdoutStaysCleanAndHelpWorks) {
  const std::string out = dir_ + "/stdout.txt";
  ASSERT_EQ(Capture({"--camera", "cam0", "--backend", "images", "--source", kGoldenDir, "--rate", "max", "--once",
                     "--lcm-url", "memq://", "--json-out", "-"},
                    out),
            0);
  // libapriltag's JPEG decoder prints warnings with printf: they must not reach the JSON stream.
  const auto lines = ReadJsonLines(out);
  EXPECT_EQ(lines.size(), 3u);
  std::ifstream in(out);
  for (std::string l; std::getline(in, l);) EXPECT_EQ(l.front(), '{') << l;
  EXPECT_NE(ReadFile(dir_ + "/stderr.txt").find("pjepg"), std::string::npos) << "the warnings go to stderr";

  ASSERT_EQ(Capture({"--help"}, out), 0);
  const std::string help = ReadFile(out);
  for (const char* flag : {"--camera", "--backend", "--source", "--rate", "--once", "--json-out", "--config",
                           "--max-hamming", "--min-margin", "--pixel-format", "--status-period", "--channel-prefix"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
  }
}

TEST_F(CaptureCliTest, BadConfigurationExitsWithTwo) {
  WriteFrames("cam0", 2);
  const std::string src = dir_ + "/cam0";
  const std::vector<std::string> base = {"--camera", "cam0", "--backend", "images", "--rate", "max", "--once",
                                         "--lcm-url", "memq://"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  EXPECT_EQ(Capture(with({"--source", dir_ + "/nope"})), 2);
  EXPECT_NE(ReadFile(dir_ + "/stderr.txt").find("no PNG/JPEG files"), std::string::npos);
  EXPECT_EQ(Capture(with({"--source", src, "--family", "tag99h9"})), 2);
  EXPECT_EQ(Capture(with({"--source", src, "--rate", "fast"})), 2);
  EXPECT_EQ(Capture(with({"--source", src, "--decimate", "0"})), 2);
  EXPECT_EQ(Capture(with({"--source", src, "--no-such-flag"})), 2);
  EXPECT_EQ(Capture({"--backend", "images", "--source", src, "--once", "--lcm-url", "memq://"}), 2);  // no camera
  EXPECT_EQ(Capture(with({"--source", src, "--config", dir_ + "/missing.yaml"})), 2);
  EXPECT_EQ(Capture({"--camera", "cam0", "--device", "/dev/video9", "--pixel-format", "RGB3", "--lcm-url",
                     "memq://"}),
            2);
  EXPECT_NE(ReadFile(dir_ + "/stderr.txt").find("unsupported pixel format 'RGB3'"), std::string::npos);
}

TEST_F(CaptureCliTest, RigYamlConfiguresTheCameraAndFlagsOverrideIt) {
  WriteFrames("frames", 4);
  {
    std::ofstream yaml(dir_ + "/rig.yaml");
    yaml << "rig: test\n"
            "lcm:\n  url: \"bogus://\"\n  channel_prefix: \"T1_\"\n"
            "detector:\n  quad_decimate: 1.0\n  max_hamming: 1\n"
            "cameras:\n"
            "  - id: cam0\n    backend: images\n    source: frames\n    fps: 10\n    rate: max\n"
            "  - id: cam1\n    backend: images\n    source: frames\n";
  }
  const std::string out = dir_ + "/out.jsonl";
  // The YAML's URL is unusable: the flag must win; the YAML's fps (10) gives the utime spacing.
  ASSERT_EQ(Capture({"--config", dir_ + "/rig.yaml", "--camera", "cam0", "--once", "--lcm-url", "memq://",
                     "--json-out", out}),
            0)
      << ReadFile(dir_ + "/stderr.txt");
  const auto lines = ReadJsonLines(out);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1]["utime"].get<int64_t>() - lines[0]["utime"].get<int64_t>(), 100000);
  EXPECT_EQ(lines[0]["detections"].size(), 3u);
  EXPECT_NE(ReadFile(dir_ + "/stderr.txt").find("T1_TAGS_cam0"), std::string::npos);
  // Without the override the YAML's URL is used, and fails as bad configuration.
  EXPECT_EQ(Capture({"--config", dir_ + "/rig.yaml", "--camera", "cam0", "--once"}), 2);
  EXPECT_EQ(Capture({"--config", dir_ + "/rig.yaml", "--camera", "cam7", "--once", "--lcm-url", "memq://"}), 2);
  EXPECT_NE(ReadFile(dir_ + "/stderr.txt").find("cam0, cam1"), std::string::npos);
}

TEST_F(CaptureCliTest, SigtermStopsWithinASecondAndSighupReopensJsonOut) {
  WriteFrames("cam0", 3);
  const std::string out = dir_ + "/out.jsonl";
  const Child c = Spawn({CaptureBinary(), "--camera", "cam0", "--backend", "images", "--source", dir_ + "/cam0",
                         "--loop", "--fps", "50", "--lcm-url", "memq://", "--json-out", out},
                        {}, "", dir_ + "/stderr.txt");
  ASSERT_TRUE(WaitFor(5, [&] { return ReadJsonLines(out).size() >= 5; }));
  std::filesystem::rename(out, out + ".1");
  ::kill(c.pid, SIGHUP);
  ASSERT_TRUE(WaitFor(5, [&] { return ReadJsonLines(out).size() >= 5; })) << "SIGHUP should reopen --json-out";
  EXPECT_TRUE(WaitExit(c.pid, 0.2) == std::nullopt) << "SIGHUP must not stop the daemon";
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(c.pid, SIGTERM);
  const auto code = WaitExit(c.pid, 3.0);
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  EXPECT_LT(stop_s, 1.0);
  // Seq continues across the reopened file.
  const auto before = ReadJsonLines(out + ".1");
  const auto after = ReadJsonLines(out);
  ASSERT_FALSE(before.empty());
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.front()["seq"].get<int64_t>(), before.back()["seq"].get<int64_t>() + 1);
  const std::string log = ReadFile(dir_ + "/stderr.txt");
  EXPECT_NE(log.find("SIGHUP"), std::string::npos);
  EXPECT_NE(log.find("signal 15"), std::string::npos);
}

}  // namespace
}  // namespace rigrecon::capture::testing
