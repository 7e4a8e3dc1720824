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

}  // namespace
}  // namespace rigrecon::config
