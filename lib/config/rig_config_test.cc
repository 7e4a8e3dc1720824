#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/check.h"
#include "config/rig_config.h"

namespace rigrecon::config {
namespace {

constexpr const char* kRig = R"(
rig: test
lcm: {url: "memq://", channel_prefix: "A.", channel_suffix: ""}
tags: {family: tag36h11, object_ids: [0, 1, 2], world_ids: [10], reference_id: 20}
detector: {quad_decimate: 1.5, nthreads: 2, max_hamming: 1}
cameras:
  - {id: cam0, backend: images, source: cam0, timestamps: cam0/timestamps.txt, clock_offset_us: -33333}
  - {id: cam1, backend: v4l2, source: /dev/video3, width: 1280, height: 720, pixel_format: MJPG}
reconstruct: {window: 40, step: 5}
)";

TEST(RigConfig, ParsesAndResolvesPaths) {
  const RigConfig c = ParseRigConfig(kRig, "/data/rig");
  EXPECT_EQ(c.name, "test");
  EXPECT_EQ(c.lcm.url, "memq://");
  EXPECT_EQ(c.lcm.channel_prefix, "A.");
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.cameras[0].source, "/data/rig/cam0");
  EXPECT_EQ(c.cameras[0].timestamps, "/data/rig/cam0/timestamps.txt");
  EXPECT_EQ(c.cameras[0].clock_offset_us, -33333);
  EXPECT_EQ(c.cameras[1].source, "/dev/video3");
  EXPECT_EQ(c.cameras[1].pixel_format, "MJPG");
  EXPECT_EQ(c.detector.quad_decimate, 1.5);
  EXPECT_EQ(c.detector.nthreads, 2);
  EXPECT_EQ(c.detector.family, "tag36h11");
  EXPECT_EQ(*c.tags.reference_id, 20);
  EXPECT_EQ(c.reconstruct.window, 40);
  EXPECT_EQ(c.reconstruct.keyframe_history, 600);
  EXPECT_NE(c.FindCamera("cam1"), nullptr);
  EXPECT_EQ(c.FindCamera("cam7"), nullptr);
}

TEST(RigConfig, YamlRoundTrip) {
  const RigConfig c = ParseRigConfig(kRig, "/data/rig");
  const RigConfig back = ParseRigConfig(RigConfigToYaml(c), "/elsewhere");
  EXPECT_EQ(back.cameras[0].source, "/data/rig/cam0");
  EXPECT_EQ(back.cameras[1].width, 1280);
  EXPECT_EQ(back.tags.object_ids, c.tags.object_ids);
  EXPECT_EQ(back.reconstruct.step, 5);
}

void ExpectError(const std::string& yaml, const std::string& fragment) {
  try {
    ParseRigConfig(yaml, "/x");
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(RigConfig, BadInputNamesTheProblem) {
  ExpectError("cameras: [{id: a, backend: webcam, source: x}]", "backend must be");
  ExpectError("cameras: [{id: a, source: x}, {id: a, source: y}]", "appears twice");
  ExpectError("cameras: [{id: 'a b', source: x}]", "id may only contain");
  ExpectError("cameras: [{id: a}]", "source is required");
  ExpectError("reconstruct: {window: 5}", "window must be >= 14");
  ExpectError("detector: {quad_decimate: fast}", "quad_decimate");
  ExpectError("detector: {family: aruco}", "unknown tag family");
  ExpectError("tags: {object_ids: [1, 2], world_ids: [2]}", "listed twice");
  ExpectError("camras: []", "unknown key 'camras'");
  ExpectError("{{{", "invalid YAML");
  EXPECT_THROW(LoadRigConfig("/nonexistent/rig.yaml"), InputError);
}

// Issue 14 items 1, 6, 7, 13: values that were accepted and then crashed or hung a process (quad_decimate
// 1e308, quad_sigma 1000, period_us 1, clock_offset_us 9e18, reference_id -4) and an intrinsics file that is
// missing, a directory or unreadable. Each is refused at start-up, naming the key.
TEST(HostileConfig, ValuesOutsideWhatMakesSenseAreRefused) {
  ExpectError("detector: {quad_decimate: 1e308}", "quad_decimate must be in 1..32");
  ExpectError("detector: {quad_decimate: 1000}", "quad_decimate must be in 1..32");
  ExpectError("detector: {quad_sigma: 1000}", "quad_sigma must be in 0..10");
  ExpectError("reconstruct: {period_us: 1}", "period_us must be in 1000..10000000");
  ExpectError("reconstruct: {period_us: 100000000000}", "period_us must be in");
  ExpectError("reconstruct: {sync_tolerance_us: 9000000000000000000}", "sync_tolerance_us must be <=");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: 9000000000000000000}]", "clock_offset_us must be within");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: 1000000000000000}]", "clock_offset_us must be within");
  ExpectError("cameras: [{id: a, source: x, clock_offset_us: -1000000000000000}]", "clock_offset_us must be within");
  ExpectError("tags: {reference_id: -4}", "reference_id: negative");
  ExpectError("cameras: [{id: a, backend: v4l2, source: /dev/video0, width: 100000}]", "<= 16384");
  // Sane values still load.
  EXPECT_NO_THROW(ParseRigConfig("cameras: [{id: a, source: x, clock_offset_us: -3600000000}]\n"
                                 "reconstruct: {period_us: 1000}\ndetector: {quad_decimate: 32, quad_sigma: 10}", "/x"));
}

TEST(HostileConfig, IntrinsicsFileMustBeAReadableRegularFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "rigrecon_hostile_config";
  std::filesystem::create_directories(dir);
  const std::string yaml_prefix = "cameras: [{id: a, source: x, intrinsics: ";
  ExpectError(yaml_prefix + "missing.yaml}]", "intrinsics file '/x/missing.yaml' does not exist");
  try {
    ParseRigConfig(yaml_prefix + dir.string() + "}]", "/x");
    ADD_FAILURE() << "a directory was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is not a regular file"), std::string::npos) << e.what();
  }
  const std::string empty = (dir / "empty.yaml").string();
  std::ofstream(empty).close();
  EXPECT_THROW(ParseRigConfig(yaml_prefix + empty + "}]", "/x"), InputError);
  const std::string good = (dir / "cam.yaml").string();
  std::ofstream(good) << "%YAML:1.0\ncamera_matrix: []\n";
  EXPECT_NO_THROW(ParseRigConfig(yaml_prefix + good + "}]", "/x"));
  if (::geteuid() != 0) {  // root reads anything
    std::filesystem::permissions(good, std::filesystem::perms::none);
    EXPECT_THROW(ParseRigConfig(yaml_prefix + good + "}]", "/x"), InputError);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rigrecon::config
