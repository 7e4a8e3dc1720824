// The rig YAML's `intrinsics:` (docs/formats.md "Rig configuration"): read at load time with lib/camera's
// readers into CameraConfig::model (rigrecon's pixel convention), relative to the YAML file, any of the three
// calibration formats; a broken file fails naming the rig file, the camera's key and the calibration field.
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "camera/calibration_io.h"
#include "common/check.h"
#include "config/rig_config.h"

namespace rigrecon::config {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class RigIntrinsics : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rigrecon_rig_intrinsics_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    model_.image_size = {640, 480};
    model_.K = {400.25, 401.5, 320.0, 240.0};
    model_.distortion = {camera::DistortionModel::kRadTan, {-0.3, 0.09, 1e-4, -2e-4, -0.01}};
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Rig(const std::string& camera_lines) const {
    const std::string path = (dir_ / "rig.yaml").string();
    std::ofstream(path) << "rig: t\nlcm: {url: \"memq://\"}\ntags: {object_ids: [0]}\ncameras:\n" << camera_lines;
    return path;
  }

  camera::CameraModel Radtan4() const {  // Kalibr's radtan: 4 coefficients
    camera::CameraModel m = model_;
    m.distortion.coeffs.resize(4);
    return m;
  }

  fs::path dir_;
  camera::CameraModel model_;
};

TEST_F(RigIntrinsics, LoadsEachFormatRelativeToTheRigFile) {
  camera::WriteOpenCvCalibration(model_, (dir_ / "cam0.yaml").string());
  camera::WriteRosCameraInfo(model_, "cam1", (dir_ / "cam1_ros.yaml").string());
  camera::CameraModel fisheye = model_;
  fisheye.distortion = {camera::DistortionModel::kEquidistant, {0.01, -0.02, 0.003, -0.001}};
  camera::WriteKalibrCamchain({{"cam0", Radtan4(), std::nullopt, ""}, {"cam1", fisheye, Eigen::Matrix4d::Identity(), ""}},
                              (dir_ / "camchain.yaml").string());
  const RigConfig cfg = LoadRigConfig(Rig(
      "  - {id: a, source: a, intrinsics: cam0.yaml}\n"
      "  - {id: b, source: b, intrinsics: cam1_ros.yaml}\n"
      "  - {id: c, source: c, intrinsics: \"camchain.yaml#cam1\"}\n"
      "  - {id: d, source: d}\n"
      "  - {id: e, backend: v4l2, source: /dev/video0, width: 640, height: 480, intrinsics: cam0.yaml}\n"));
  ASSERT_EQ(cfg.cameras.size(), 5u);
  ASSERT_TRUE(cfg.cameras[0].model.has_value());
  EXPECT_EQ(*cfg.cameras[0].model, model_);
  EXPECT_EQ(cfg.cameras[0].intrinsics, (dir_ / "cam0.yaml").string());
  EXPECT_EQ(*cfg.cameras[1].model, model_);
  EXPECT_EQ(*cfg.cameras[2].model, fisheye);
  EXPECT_EQ(cfg.cameras[2].intrinsics, (dir_ / "camchain.yaml").string() + "#cam1");
  EXPECT_FALSE(cfg.cameras[3].model.has_value());
  EXPECT_EQ(*cfg.cameras[4].model, model_);
  // The OpenCV file stores OpenCV's principal point: half a pixel less than rigrecon's.
  std::ifstream in(dir_ / "cam0.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr("data: [400.25, 0, 319.5, 0, 401.5, 239.5, 0, 0, 1]"));
}

TEST_F(RigIntrinsics, ErrorsNameTheRigFileTheCameraAndTheField) {
  std::ofstream(dir_ / "bad.yaml") << "camera_matrix: [400, 0, 320, 0, 400, 240, 0, 0, 1]\n"
                                      "distortion_coefficients: [0.1, 0.2, 0.3]\n";
  const std::string rig = Rig("  - {id: a, source: a, intrinsics: bad.yaml}\n");
  try {
    LoadRigConfig(rig);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(rig + ": cameras[a].intrinsics: " + (dir_ / "bad.yaml").string() +
                                    ": distortion_coefficients: radtan takes"));
  }
  try {
    LoadRigConfig(Rig("  - {id: a, source: a, intrinsics: missing.yaml}\n"));
    FAIL();
  } catch (const InputError& e) {
    // The file is checked before the reader runs (issue 14 item 13): missing, a directory, unreadable.
    EXPECT_THAT(e.what(), HasSubstr("camera 'a': intrinsics file '" + (dir_ / "missing.yaml").string() + "' does not exist"));
  }
  camera::WriteOpenCvCalibration(model_, (dir_ / "cam0.yaml").string());
  try {
    LoadRigConfig(Rig("  - {id: a, backend: v4l2, source: /dev/video0, width: 1280, height: 720, intrinsics: cam0.yaml}\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras[a].intrinsics: " + (dir_ / "cam0.yaml").string() +
                                    ": calibrated for 640x480 px, but the camera is configured for 1280x720"));
  }
  camera::WriteKalibrCamchain({{"cam0", Radtan4(), std::nullopt, ""}, {"cam1", Radtan4(), Eigen::Matrix4d::Identity(), ""}},
                              (dir_ / "camchain.yaml").string());
  EXPECT_THROW(LoadRigConfig(Rig("  - {id: a, source: a, intrinsics: camchain.yaml}\n")), InputError);
  try {
    LoadRigConfig(Rig("  - {id: a, source: a, intrinsics: \"camchain.yaml#cam7\"}\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camchain.yaml: cam7: no such camera in the camchain"));
  }
}

}  // namespace
}  // namespace rigrecon::config
