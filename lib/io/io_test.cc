#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "common/check.h"
#include "io/groundtruth.h"
#include "io/json_util.h"
#include "io/observations.h"

namespace rigrecon::io {
namespace {

TEST(Observations, RoundTrip) {
  Observations obs;
  obs.cameras.push_back({"cam0", 640, 480, Eigen::Vector4d(500, 500, 320, 240), {}});
  obs.cameras.push_back({"cam1", 1280, 720, std::nullopt, {}});
  obs.frames.push_back({10, "cam0", {{"1:0", {1.5, 2.25}}, {"1:c", {3, 4}}}});
  obs.frames.push_back({20, "cam1", {{"2:3", {100.125, 7}}}});
  const Observations back = ParseObservations(ObservationsToJson(obs));
  ASSERT_EQ(back.cameras.size(), 2u);
  EXPECT_EQ(back.cameras[0].K->x(), 500);
  EXPECT_FALSE(back.cameras[1].K.has_value());
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_EQ(back.frames[0].points.at("1:0"), Eigen::Vector2d(1.5, 2.25));
  EXPECT_EQ(back.frames[1].utime, 20);
}

TEST(Observations, RejectsBadInputWithMessage) {
  EXPECT_THROW(ParseObservations("{"), InputError);
  EXPECT_THROW(ParseObservations(R"({"format":"other/1","cameras":[],"frames":[]})"), InputError);
  try {
    ParseObservations(R"({"format":"rigrecon.observations/1","cameras":[{"id":"a"}],
                          "frames":[{"utime":0,"camera":"b","points":{}}]})");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown camera 'b'"), std::string::npos);
  }
  EXPECT_THROW(ParseObservations(R"({"format":"rigrecon.observations/1","cameras":[{"id":"a"}],
                          "frames":[{"utime":0,"camera":"a","points":{"1:0":[1]}}]})"), InputError);
}

TEST(GroundTruth, RoundTrip) {
  GroundTruth gt;
  TruthCamera cam;
  cam.id = "cam0";
  cam.width = 640;
  cam.height = 480;
  cam.K = Eigen::Vector4d(800, 800, 320, 240);
  cam.T_camera_world = Eigen::Matrix4d::Identity();
  cam.clock_offset_us = -250;
  gt.cameras.push_back(cam);
  gt.object_points["0:0"] = Eigen::Vector3d(0.1, 0.2, 0.3);
  TruthObjectFrame f;
  f.utime = 33333;
  f.angle = 0.5;
  f.t = Eigen::Vector2d(1, 2);
  gt.object_frames.push_back(f);
  gt.reference_tag = 20;
  const GroundTruth back = ParseGroundTruth(GroundTruthToJson(gt));
  ASSERT_EQ(back.cameras.size(), 1u);
  EXPECT_EQ(back.cameras[0].clock_offset_us, -250);
  EXPECT_EQ(*back.reference_tag, 20);
  EXPECT_EQ(back.object_frames[0].t, Eigen::Vector2d(1, 2));
  EXPECT_EQ(back.object_points.at("0:0"), Eigen::Vector3d(0.1, 0.2, 0.3));
}

}  // namespace
}  // namespace rigrecon::io

namespace rigrecon::io {
namespace {

// DumpJson's 17-digit mode: nlohmann's layout exactly where there are no floats, every float read back to the
// same double, and each written with 17 significant digits.
TEST(DumpJson, SeventeenDigitsKeepsLayoutAndValues) {
  Json j = {{"format", "x/1"}, {"n", 3}, {"neg", -7}, {"ok", true}, {"none", nullptr}, {"empty", Json::object()},
            {"list", Json::array()}, {"nested", {{"a", {1, 2, {{"b", "c\xff"}}}}}}};
  for (int indent : {-1, 0, 1, 2}) {
    EXPECT_EQ(DumpJson(j, indent, JsonNumbers::kSeventeenDigits), DumpJson(j, indent)) << "indent " << indent;
  }
  const std::vector<double> values = {0.1, 1.0, -2.5e-300, 1e300, 123456789.0, 1.0 / 3.0, -0.0};
  j["floats"] = values;
  j["inf"] = std::numeric_limits<double>::infinity();
  for (int indent : {-1, 1}) {
    const std::string text = DumpJson(j, indent, JsonNumbers::kSeventeenDigits);
    const Json back = Json::parse(text);
    ASSERT_EQ(back["floats"].size(), values.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      EXPECT_TRUE(back["floats"][i].is_number_float()) << text;
      EXPECT_EQ(back["floats"][i].get<double>(), values[i]);
    }
    EXPECT_TRUE(back["inf"].is_null());
    EXPECT_EQ(back["n"], 3);
  }
  const std::string compact = DumpJson(Json{{"x", 0.1}, {"y", 1.0}}, -1, JsonNumbers::kSeventeenDigits);
  EXPECT_EQ(compact, "{\"x\":0.10000000000000001,\"y\":1.0}");
  EXPECT_EQ(DumpJson(Json(1.0 / 3.0), -1, JsonNumbers::kSeventeenDigits), "0.33333333333333331");
}

}  // namespace
}  // namespace rigrecon::io
