// The observations JSON carries each camera's model (docs/formats.md "Observations"): K and the optional
// "distortion" round-trip exactly (every double), "distortion" is absent for a camera without one, and a bad
// model is rejected naming the camera and the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/check.h"
#include "io/observations.h"

namespace rigrecon::io {
namespace {

using ::testing::HasSubstr;

TEST(ObservationsCameraModel, RoundTripsDistortionToTheLastBit) {
  Observations obs;
  CameraInfo a;
  a.id = "cam0";
  a.width = 640;
  a.height = 480;
  a.K = Eigen::Vector4d(412.31234567890123, 413.98765432109871, 320.1 / 3.0, 241.07);
  a.distortion = {camera::DistortionModel::kRadTan, {-0.3 / 7.0, 0.1 / 3.0, 1e-3 / 9.0, -5e-4, -0.02 / 11.0}};
  CameraInfo b = a;
  b.id = "cam1";
  b.distortion = {camera::DistortionModel::kEquidistant, {-0.01 / 3.0, 0.05, -0.07, 0.03 / 7.0}};
  CameraInfo c = a;
  c.id = "cam2";
  c.distortion = {};
  obs.cameras = {a, b, c};
  const std::string json = ObservationsToJson(obs);
  EXPECT_THAT(json, HasSubstr("\"model\": \"radtan\""));
  EXPECT_THAT(json, HasSubstr("\"model\": \"equidistant\""));
  const Observations back = ParseObservations(json);
  ASSERT_EQ(back.cameras.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back.cameras[i].K, obs.cameras[i].K);
    EXPECT_EQ(back.cameras[i].distortion, obs.cameras[i].distortion);
    ASSERT_TRUE(back.cameras[i].Model().has_value());
    EXPECT_EQ(*back.cameras[i].Model(), *obs.cameras[i].Model());
  }
  // No distortion: no "distortion" key at all (3 cameras, 2 keys).
  size_t keys = 0;
  for (size_t pos = json.find("\"distortion\""); pos != std::string::npos; pos = json.find("\"distortion\"", pos + 1)) ++keys;
  EXPECT_EQ(keys, 2u);
  // Without K there is no model.
  CameraInfo bare;
  bare.id = "x";
  EXPECT_FALSE(bare.Model().has_value());
}

TEST(ObservationsCameraModel, RejectsBadModelsNamingCameraAndField) {
  const auto parse = [](const std::string& camera) {
    try {
      ParseObservations(R"({"format":"rigrecon.observations/1","cameras":[)" + camera + R"(],"frames":[]})", "obs.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(parse(R"({"id":"c","K":[500,500,320,240],"distortion":{"model":"fisheye","coeffs":[0,0,0,0]}})"),
              HasSubstr("obs.json: camera 'c': distortion.model: unknown model 'fisheye'"));
  EXPECT_THAT(parse(R"({"id":"c","K":[500,500,320,240],"distortion":{"model":"radtan","coeffs":[0.1,0,0]}})"),
              HasSubstr("camera 'c': distortion.coeffs: radtan takes 4, 5 or 8 coefficients, not 3"));
  EXPECT_THAT(parse(R"({"id":"c","K":[500,500,320,240],"distortion":{"model":"equidistant"}})"),
              HasSubstr("camera 'c': distortion.coeffs: missing"));
  EXPECT_THAT(parse(R"({"id":"c","distortion":{"model":"radtan","coeffs":[0.1,0,0,0]}})"),
              HasSubstr("camera 'c': distortion without K"));
  EXPECT_THAT(parse(R"({"id":"c","K":[0,500,320,240]})"), HasSubstr("camera 'c': K: fx and fy must be positive"));
  EXPECT_EQ(parse(R"({"id":"c","K":[500,500,320,240],"distortion":{"model":"radtan","coeffs":[-0.3,0.1,0,0,0.01]}})"),
            "no error");
}

}  // namespace
}  // namespace rigrecon::io
