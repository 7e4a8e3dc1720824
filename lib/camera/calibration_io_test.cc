// Calibration files: each format round-trips exactly (17 significant digits), OpenCV files interoperate with
// cv::FileStorage in both directions, the pixel convention is converted (+0.5 on cx, cy), and broken files
// fail naming the file and the field.
#include "camera/calibration_io.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/check.h"

namespace rigrecon::camera {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rigrecon_calib_io_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

CameraModel RadTan5() {
  CameraModel m;
  m.image_size = {640, 480};
  m.K = {412.31234567890123, 413.9876543210987, 320.41, 241.07};
  m.distortion = {DistortionModel::kRadTan, {-0.30123456789, 0.0987654321, 1.1e-3, -4.3e-4, -0.0211}};
  return m;
}

CameraModel Rational8() {
  CameraModel m = RadTan5();
  m.distortion.coeffs = {-0.3, 0.08, 5e-4, 2e-4, 0.01, 0.05, 0.01, 0.001};
  return m;
}

CameraModel Equidistant() {
  CameraModel m;
  m.image_size = {640, 480};
  m.K = {250.5, 250.75, 319.9, 240.2};
  m.distortion = {DistortionModel::kEquidistant, {-0.01, 0.05, -0.07, 0.03}};
  return m;
}

CameraModel RadTan4() {
  CameraModel m = RadTan5();
  m.distortion.coeffs.resize(4);
  return m;
}

CameraModel NoDistortion() {
  CameraModel m = RadTan5();
  m.distortion = {};
  return m;
}

TEST(OpenCvCalibration, RoundTripsEveryModel) {
  for (const CameraModel& m : {RadTan5(), RadTan4(), Rational8(), Equidistant(), NoDistortion()}) {
    const std::string path = TempPath("opencv.yaml");
    WriteOpenCvCalibration(m, path);
    EXPECT_EQ(ReadOpenCvCalibration(path), m);
    EXPECT_EQ(DetectCalibrationFormat(path), CalibrationFormat::kOpenCv);
    EXPECT_EQ(ReadCameraCalibration(path), m);
  }
}

TEST(OpenCvCalibration, FileStorageReadsOursInOpenCvsPixelConvention) {
  const CameraModel m = RadTan5();
  const std::string path = TempPath("ours.yaml");
  WriteOpenCvCalibration(m, path);
  cv::FileStorage fs(path, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat K, D;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
  EXPECT_EQ(K.at<double>(0, 0), m.K[0]);
  EXPECT_EQ(K.at<double>(1, 1), m.K[1]);
  EXPECT_EQ(K.at<double>(0, 2), m.K[2] - 0.5);  // OpenCV: centre of the top-left pixel at (0, 0)
  EXPECT_EQ(K.at<double>(1, 2), m.K[3] - 0.5);
  ASSERT_EQ(D.total(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(D.at<double>(i), m.distortion.coeffs[i]);
}

TEST(OpenCvCalibration, ReadsWhatFileStorageWrites) {
  const std::string path = TempPath("cv.yaml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 720;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 900.125, 0, 639.5, 0, 901.25, 359.5, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << -0.25, 0.07, 0.001, -0.002, -0.01);
  }
  const CameraModel m = ReadOpenCvCalibration(path);
  EXPECT_EQ(m.image_size, (std::array<int, 2>{1280, 720}));
  EXPECT_EQ(m.K, (std::array<double, 4>{900.125, 901.25, 640.0, 360.0}));
  EXPECT_EQ(m.distortion.model, DistortionModel::kRadTan);
  EXPECT_EQ(m.distortion.coeffs, (std::vector<double>{-0.25, 0.07, 0.001, -0.002, -0.01}));
}

TEST(OpenCvCalibration, FourteenCoefficientsWithZeroPrismTermsReadAsRational) {
  const std::string path = TempPath("cv14.yaml");
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 500, 0, 319.5, 0, 500, 239.5, 0, 0, 1);
    cv::Mat d = cv::Mat::zeros(1, 14, CV_64F);
    d.at<double>(0) = -0.3;
    d.at<double>(5) = 0.05;
    fs << "distortion_coefficients" << d;
  }
  const CameraModel m = ReadOpenCvCalibration(path);
  EXPECT_EQ(m.distortion.coeffs.size(), 8u);
  EXPECT_EQ(m.distortion.coeffs[5], 0.05);
  WriteFile(path, "camera_matrix: [500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]\n"
                  "distortion_coefficients: [-0.3, 0, 0, 0, 0, 0, 0, 0, 0.01, 0, 0, 0]\n");
  EXPECT_THROW(
      {
        try {
          ReadOpenCvCalibration(path);
        } catch (const InputError& e) {
          EXPECT_THAT(e.what(), HasSubstr("distortion_coefficients: thin-prism"));
          throw;
        }
      },
      InputError);
}

TEST(RosCameraInfo, RoundTripsEveryRosModel) {
  for (const CameraModel& m : {RadTan5(), Rational8(), Equidistant(), NoDistortion()}) {
    const std::string path = TempPath("ros.yaml");
    WriteRosCameraInfo(m, "left", path);
    const RosCameraInfo info = ReadRosCameraInfo(path);
    EXPECT_EQ(info.camera_name, "left");
    CameraModel expected = m;
    EXPECT_EQ(info.model, expected);
    EXPECT_EQ(DetectCalibrationFormat(path), CalibrationFormat::kRosCameraInfo);
  }
  // plumb_bob has 5 coefficients: a 4-coefficient model comes back with k3 = 0.
  const std::string path = TempPath("ros4.yaml");
  WriteRosCameraInfo(RadTan4(), "c", path);
  CameraModel with_k3 = RadTan4();
  with_k3.distortion.coeffs.push_back(0.0);
  EXPECT_EQ(ReadRosCameraInfo(path).model, with_k3);
}

TEST(RosCameraInfo, ReadsAMessageDump) {
  const std::string path = TempPath("msg.yaml");
  WriteFile(path, "header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: cam}\nheight: 480\nwidth: 640\n"
                  "distortion_model: equidistant\nD: [0.1, -0.02, 0.003, -0.0004]\n"
                  "K: [300.0, 0.0, 319.5, 0.0, 301.0, 239.5, 0.0, 0.0, 1.0]\n"
                  "R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
                  "P: [300.0, 0.0, 319.5, 0.0, 0.0, 301.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]\n"
                  "binning_x: 0\nbinning_y: 0\n");
  EXPECT_EQ(DetectCalibrationFormat(path), CalibrationFormat::kRosCameraInfo);
  const CameraModel m = ReadCameraCalibration(path);
  EXPECT_EQ(m.image_size, (std::array<int, 2>{640, 480}));
  EXPECT_EQ(m.K, (std::array<double, 4>{300, 301, 320, 240}));
  EXPECT_EQ(m.distortion.model, DistortionModel::kEquidistant);
  EXPECT_EQ(m.distortion.coeffs, (std::vector<double>{0.1, -0.02, 0.003, -0.0004}));
}

TEST(KalibrCamchain, RoundTripsWithExtrinsics) {
  KalibrCamera a{"cam0", RadTan4(), std::nullopt, "/cam0/image_raw"};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Matrix3d(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  T.topRightCorner<3, 1>() = Eigen::Vector3d(-0.12, 0.003, 0.01);
  KalibrCamera b{"cam1", Equidistant(), T, "/cam1/image_raw"};
  const std::string path = TempPath("camchain.yaml");
  WriteKalibrCamchain({a, b}, path);
  const std::vector<KalibrCamera> back = ReadKalibrCamchain(path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].model, a.model);
  EXPECT_EQ(back[0].rostopic, a.rostopic);
  EXPECT_FALSE(back[0].T_cn_cnm1.has_value());
  EXPECT_EQ(back[1].model, b.model);
  ASSERT_TRUE(back[1].T_cn_cnm1.has_value());
  EXPECT_EQ(*back[1].T_cn_cnm1, T);
  EXPECT_EQ(DetectCalibrationFormat(path), CalibrationFormat::kKalibrCamchain);
  EXPECT_EQ(ReadCameraCalibration(path, "cam1"), b.model);
  EXPECT_THROW(ReadCameraCalibration(path), InputError);  // two cameras: which one?
  // Kalibr's integer-centre convention: pu = cx - 0.5.
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr(", 319.91000000000003, 240.56999999999999]"));
  // A rational model cannot be written as Kalibr radtan.
  EXPECT_THROW(WriteKalibrCamchain({{"cam0", Rational8(), std::nullopt, ""}}, TempPath("bad.yaml")), InputError);
}

// Each broken file: the message names the file and the field.
TEST(CalibrationErrors, NameTheFileAndTheField) {
  struct Case {
    const char* text;
    const char* field;
  };
  const Case cases[] = {
      {"distortion_coefficients: [0, 0, 0, 0, 0]\n", "camera_matrix: missing"},
      {"camera_matrix: [500, 1, 320, 0, 500, 240, 0, 0, 1]\n", "camera_matrix: not a pinhole matrix"},
      {"camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0]\n", "camera_matrix: 8 values"},
      {"camera_matrix: [-500, 0, 320, 0, 500, 240, 0, 0, 1]\n", "K: fx and fy must be positive"},
      {"camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_coefficients: [-0.3, 0.1, 0, 0, 0, 0.1]\n",
       "distortion_coefficients: radtan takes"},
      {"camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_model: kannala\n"
       "distortion_coefficients: [0.1, 0, 0, 0]\n",
       "distortion_model: unknown distortion model 'kannala'"},
      {"camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [500, 0, 320, 0, 500, 240, 0, 0]\n",
       "camera_matrix.data: 8 values for 3×3"},
      {"camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\nimage_width: 640\n", "image_height: missing"},
      {"camera_name: x\ncamera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\n"
       "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 8, data: [1, 0, 0, 0, 0, 0, 0, 0]}\n",
       "distortion_coefficients: plumb_bob takes 5"},
      {"K: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_model: fov\nD: [0.5]\n",
       "distortion_model: unknown ROS distortion model 'fov'"},
      {"cam0:\n  camera_model: omni\n  intrinsics: [1, 2, 3, 4, 5]\n", "cam0.camera_model: 'omni' is not supported"},
      {"cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n  distortion_model: radtan\n"
       "  distortion_coeffs: [0.1, 0.2, 0.0]\n  resolution: [640, 480]\n",
       "cam0.distortion_coeffs: radtan takes 4"},
      {"cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n  distortion_model: none\n"
       "  resolution: [640, 480]\n  T_cn_cnm1: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
       "cam0.T_cn_cnm1: not a rigid transform"},
      {"camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_coefficients: [-200, 0, 0, 0]\n",
       "the model folds back"},
      {"camera_matrix: [500, 0, 320\n", "invalid YAML"},
      // Found by fuzz_calibration (fuzz/corpus/fuzz_calibration/kalibr_resolution_4e98): a resolution beyond int
      // reached static_cast<int> (undefined behaviour) before it was bounded.
      {"cam0:\n  camera_model: pinhole\n  intrinsics: [500, 500, 320, 240]\n  distortion_model: none\n"
       "  resolution: [640, 422222222222222222222222222222222222222222222222222222222222222222222222222222222222222]\n",
       "cam0.resolution: expected [width, height], integers in 1..16384"},
      // Found by fuzz_calibration (fuzz/corpus/fuzz_calibration/opencv_rows_times_cols_overflow): rows × cols of
      // 1777774 × 3203 overflowed int before the data's length was compared with it.
      {"camera_matrix:\n  rows: 1777774\n  cols: 3203\n  data: [410.5, 0,  0, 1]\n", "camera_matrix.rows: 1777774 is not in 1..64"},
      {"camera_matrix:\n  rows: 3\n  cols: -3\n  data: [410.5, 0,  0, 1]\n", "camera_matrix.cols: -3 is not in 1..64"},
  };
  for (const Case& c : cases) {
    const std::string path = TempPath("broken.yaml");
    WriteFile(path, c.text);
    try {
      ReadCameraCalibration(path);
      ADD_FAILURE() << "no error for:\n" << c.text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path + ": ")) << c.text;
      EXPECT_THAT(e.what(), HasSubstr(c.field)) << c.text;
    }
  }
  try {
    ReadCameraCalibration(TempPath("does_not_exist.yaml"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does_not_exist.yaml: cannot open"));
  }
}

}  // namespace
}  // namespace rigrecon::camera
