// Issue 14 items 1, 2, 3, 12 (decoder part): images and detector settings an attacker (or a broken camera)
// supplies. None may crash the daemon; each is a dropped frame whose reason is counted, and a corrupt image is
// never published as if it were good.
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/capture_daemon.h"
#include "capture/image_decode.h"
#include "capture/image_probe.h"
#include "capture/tag_detector.h"
#include "common/check.h"
#include "subprocess.h"
#include "tag_scene.h"

namespace rigrecon::capture {
namespace {

const std::string kGolden = std::string(RIGRECON_SOURCE_DIR) + "/tests/data/apriltag-v3.4.0";

std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}

std::vector<uint8_t> EncodeScene(const std::string& ext, int width = 320, int height = 240) {
  auto tags = testing::DefaultTags(width, height);
  const cv::Mat image = testing::MakeTagScene(width, height, &tags);
  std::vector<uint8_t> out;
  cv::imencode(ext, image, out);
  return out;
}

// Offset of the first byte of entropy-coded data (after the SOS segment) of a JPEG.
std::size_t ScanStart(const std::vector<uint8_t>& jpg) {
  for (std::size_t i = 2; i + 3 < jpg.size();) {
    if (jpg[i] != 0xff) return 0;
    const std::size_t length = (std::size_t{jpg[i + 2]} << 8) | jpg[i + 3];
    if (jpg[i + 1] == 0xda) return i + 2 + length;
    i += 2 + length;
  }
  return 0;
}

// An images-backend daemon over `dir`, as fast as possible, once, on memq://.
DaemonOptions FolderOptions(const std::string& dir) {
  DaemonOptions o;
  o.camera_id = "cam0";
  o.source.source = dir;
  o.source.rate = Rate::kMax;
  o.lcm_url = "memq://";
  o.once = true;
  return o;
}

TEST(HostileDetectorTest, TinyImagesGiveNoDetectionsInsteadOfCrashingLibapriltag) {
  TagDetector detector{DetectorOptions{}};
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {640, 1}, {1, 480}, {4, 4}, {5, 5}, {30, 200}}) {
    const cv::Mat image(h, w, CV_8UC1, cv::Scalar(128));
    EXPECT_NE(detector.options().CheckImageSize(w, h), "") << w << "x" << h;
    EXPECT_TRUE(detector.Detect(image).empty()) << w << "x" << h;
  }
  EXPECT_EQ(detector.options().CheckImageSize(640, 480), "");
}

TEST(HostileDetectorTest, DecimateAndSigmaOutsideWhatLibapriltagTakesAreRejected) {
  for (double decimate : {1000.0, 1e308, 33.0, 0.5}) {
    DetectorOptions o;
    o.quad_decimate = decimate;
    EXPECT_THROW(o.Check(), InputError) << decimate;
  }
  for (double sigma : {1000.0, -11.0, 1e308}) {
    DetectorOptions o;
    o.quad_sigma = sigma;
    EXPECT_THROW(o.Check(), InputError) << sigma;
  }
  // Within range, the image must still hold the decimated kernel: 640x480 at decimate 32 is 20x15 px.
  DetectorOptions o;
  o.quad_decimate = 32;
  EXPECT_NO_THROW(o.Check());
  EXPECT_NE(o.CheckImageSize(640, 480), "");
  EXPECT_EQ(o.CheckImageSize(1280, 960), "");
  o.quad_decimate = 2;
  o.quad_sigma = 10;  // kernel 41 px
  EXPECT_NE(o.CheckImageSize(80, 80), "");
  EXPECT_EQ(o.CheckImageSize(320, 240), "");
  TagDetector detector(o);
  EXPECT_TRUE(detector.Detect(cv::Mat(40, 40, CV_8UC1, cv::Scalar(0))).empty());
}

TEST(HostileDetectorTest, DaemonDropsATooSmallFrameWithItsReason) {
  const std::string dir = testing::MakeTempDir("hostile-small");
  cv::imwrite(dir + "/frame_0000.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(7)));
  WriteBytes(dir + "/frame_0001.png", EncodeScene(".png"));
  CaptureDaemon daemon(FolderOptions(dir));
  std::vector<rigrecon::tag_frame_t> frames;
  daemon.Bus().Subscribe<rigrecon::tag_frame_t>(daemon.TagsChannel(),
      [&](const rigrecon::tag_frame_t& m, const bus::ReceiveInfo&) { frames.push_back(m); });
  EXPECT_EQ(daemon.Run(), 0);
  daemon.DrainBus();
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].seq, 1);  // seq 0 is the dropped frame: a gap
  const DaemonStats s = daemon.Stats();
  EXPECT_EQ(s.dropped, 1);
  EXPECT_EQ(s.errors, 1);
  std::filesystem::remove_all(dir);
}

TEST(HostileDetectorTest, JsonOutSurvivesANonUtf8FileName) {
  // Item 5: --json-out stopped with "internal error" (nlohmann type_error.316) at an image named m_\xff.png.
  const std::string dir = testing::MakeTempDir("hostile-utf8");
  WriteBytes(dir + "/m_\xff.png", EncodeScene(".png"));
  DaemonOptions o = FolderOptions(dir);
  o.json_out = dir + "/out.jsonl";
  CaptureDaemon daemon(o);
  EXPECT_EQ(daemon.Run(), 0);
  EXPECT_EQ(daemon.Stats().published, 1);
  std::ifstream in(o.json_out);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_NE(line.find("m_\xef\xbf\xbd.png"), std::string::npos) << line;
  std::filesystem::remove_all(dir);
}

TEST(HostileImageTest, JpegHeaderClaiming65535SquaredIsRefusedBeforeDecoding) {
  std::vector<uint8_t> jpg = EncodeScene(".jpg");
  bool patched = false;
  for (std::size_t i = 2; i + 8 < jpg.size(); ++i) {
    if (jpg[i] == 0xff && jpg[i + 1] == 0xc0) {
      for (std::size_t k = i + 5; k < i + 9; ++k) jpg[k] = 0xff;  // height, width = 65535
      patched = true;
      break;
    }
  }
  ASSERT_TRUE(patched);
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(DecodeImageBuffer(jpg, "huge.jpg", &out, &error));
  EXPECT_NE(error.find("65535x65535"), std::string::npos) << error;
  EXPECT_NE(error.find("cap"), std::string::npos) << error;
}

TEST(HostileImageTest, PngBombIsRefusedFromItsHeader) {
  std::vector<uint8_t> png = EncodeScene(".png");
  // IHDR width and height = 32000, with a correct CRC: a decoder would believe it.
  const uint32_t side = 32000;
  for (int k = 0; k < 4; ++k) {
    png[16 + static_cast<std::size_t>(k)] = static_cast<uint8_t>(side >> (24 - 8 * k));
    png[20 + static_cast<std::size_t>(k)] = static_cast<uint8_t>(side >> (24 - 8 * k));
  }
  const uLong crc = crc32(0, png.data() + 12, 17);
  for (int k = 0; k < 4; ++k) png[29 + static_cast<std::size_t>(k)] = static_cast<uint8_t>(crc >> (24 - 8 * k));
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(DecodeImageBuffer(png, "bomb.png", &out, &error));
  EXPECT_NE(error.find("32000x32000"), std::string::npos) << error;
  // A smaller cap (the camera's size) applies the same way.
  EXPECT_FALSE(DecodeImageBuffer(EncodeScene(".png"), "big.png", &out, &error, ImageLimits{100, 100, 10000}));
  EXPECT_NE(error.find("320x240"), std::string::npos) << error;
  EXPECT_TRUE(DecodeImageBuffer(EncodeScene(".png"), "ok.png", &out, &error)) << error;
}

TEST(HostileImageTest, TruncatedJpegWithAnEndMarkerAppendedIsAnError) {
  std::vector<uint8_t> jpg = EncodeScene(".jpg");
  cv::Mat out;
  std::string error;
  ASSERT_TRUE(DecodeImageBuffer(jpg, "whole.jpg", &out, &error)) << error;
  for (double keep : {0.3, 0.6, 0.95}) {
    std::vector<uint8_t> cut(jpg.begin(), jpg.begin() + static_cast<std::ptrdiff_t>(jpg.size() * keep));
    cut.push_back(0xff);
    cut.push_back(0xd9);
    EXPECT_FALSE(DecodeImageBuffer(cut, "cut.jpg", &out, &error)) << keep;
    EXPECT_NE(error.find("JPEG"), std::string::npos) << error;
  }
}

TEST(HostileImageTest, BitFlippedJpegIsMostlyDetectedAndNeverCrashes) {
  // Single bit flips in the entropy-coded data: the walk sees a bad code, a run past a block, a coefficient
  // out of the 8-bit range, stray data before the end marker or a shortfall. Huffman codes resynchronise
  // quickly, so many flips give a valid stream (measured: 52 of these 200 are caught); those cannot be told
  // from a real image without a checksum, which JPEG lacks. Before the walk pjpeg caught none of them.
  const std::vector<uint8_t> jpg = ReadBytes(kGolden + "/34085369442_304b6bafd9_c.jpg");
  const std::size_t start = ScanStart(jpg);
  ASSERT_GT(start, 0u);
  std::mt19937 rng(14);
  int detected = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    std::vector<uint8_t> flipped = jpg;
    const std::size_t at = start + rng() % (jpg.size() - 2 - start);
    flipped[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
    cv::Mat out;
    std::string error;
    if (!DecodeImageBuffer(flipped, "flip.jpg", &out, &error)) ++detected;
  }
  EXPECT_GE(detected, trials / 5) << detected << " of " << trials;
  // Header damage as well (a small file, so that every bit of its headers can be flipped): each flip either
  // decodes or is refused; none crashes.
  const std::vector<uint8_t> small = EncodeScene(".jpg", 64, 48);
  for (std::size_t at = 0; at < ScanStart(small); ++at) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> flipped = small;
      flipped[at] ^= static_cast<uint8_t>(1u << bit);
      cv::Mat out;
      std::string error;
      DecodeImageBuffer(flipped, "header.jpg", &out, &error);
    }
  }
}

TEST(HostileImageTest, GoldenPhotosStillDecodeThroughPjpeg) {
  for (const auto& entry : std::filesystem::directory_iterator(kGolden)) {
    if (entry.path().extension() != ".jpg") continue;
    const std::vector<uint8_t> bytes = ReadBytes(entry.path().string());
    const ImageProbe probe = ProbeImage(bytes.data(), bytes.size());
    EXPECT_TRUE(probe.ok) << entry.path() << ": " << probe.error;
    EXPECT_EQ(probe.kind, ImageKind::kBaselineJpeg) << entry.path();
    cv::Mat out;
    std::string error;
    EXPECT_TRUE(DecodeImageBuffer(bytes, entry.path().string(), &out, &error)) << error;
    EXPECT_EQ(out.cols, probe.width);
    EXPECT_EQ(out.rows, probe.height);
  }
}

TEST(HostileImageTest, OtherFormatsAreRefused) {
  cv::Mat out;
  std::string error;
  EXPECT_FALSE(DecodeImageBuffer(EncodeScene(".bmp"), "x.bmp", &out, &error));
  EXPECT_NE(error.find("not a PNG or JPEG"), std::string::npos) << error;
}

}  // namespace
}  // namespace rigrecon::capture
