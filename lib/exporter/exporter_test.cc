// rigrecon-export's formats read back by what reads them: lib/camera's Kalibr / OpenCV / ROS readers,
// OpenCV's own cv::FileStorage, yaml-cpp for the ROS transforms, COLMAP's text grammar; the RQ decomposition
// of refplane views; affine results refused where the format has no affine camera.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include "camera/calibration_io.h"
#include "common/check.h"
#include "exporter/export_scene.h"
#include "exporter/writers.h"
#include "io/json_util.h"
#include "refplane/refplane_result_io.h"

namespace rigrecon::exporter {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

std::string Dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("rigrecon_export_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

Json MatrixJson(const Eigen::MatrixXd& m) {
  Json j = Json::array();
  for (int r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

Eigen::Matrix4d Pose(double yaw, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

// A perspective planar result (issue 11 §3 layout) of three cameras, one tag of edge 2 units on the object.
std::string PerspectiveResult(const std::string& dir, std::vector<Eigen::Matrix4d>* poses) {
  Json j = {{"format", "rigrecon.planar_result/1"}, {"model", "perspective"}, {"status", "OK"},
            {"axis", {0, 0, 1}}, {"plane_basis", {{1, 0}, {0, 1}, {0, 0}}},
            {"frames", {{{"utime", 0}, {"angle", 0.5}, {"t", {1.0, 2.0}}}}}};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix4d T = Pose(0.7 * k, Eigen::Vector3d(0.1 * k, -0.2, 5.0 + k));
    poses->push_back(T);
    Json c = {{"id", "cam" + std::to_string(k)}, {"K", {800.0 + k, 805.0, 320.5, 240.5}},
              {"image_size", {640, 480}}, {"T_camera_rig", MatrixJson(T)},
              {"distortion", {{"model", "radtan"}, {"coeffs", {-0.1, 0.01, 0.001, -0.002}}}},
              {"points", {{"3:0", {-1, -1, 0}}, {"3:1", {1, -1, 0}}, {"3:2", {1, 1, 0}}, {"3:3", {-1, 1, 0}}, {"3:c", {0, 0, 0}}}}};
    j["cameras"].push_back(c);
  }
  const std::string path = dir + "/persp.json";
  io::WriteTextFile(path, j.dump(1));
  return path;
}

TEST(Export, KalibrCamchainReadsBackThroughLibCamera) {
  const std::string dir = Dir("kalibr");
  std::vector<Eigen::Matrix4d> T;
  const ExportScene s = LoadExportScene(PerspectiveResult(dir, &T));
  ASSERT_EQ(s.cameras.size(), 3u);
  WriteExport(s, "kalibr", dir + "/camchain.yaml");
  const auto cams = camera::ReadKalibrCamchain(dir + "/camchain.yaml");
  ASSERT_EQ(cams.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(cams[i].model.K[static_cast<std::size_t>(k)], s.cameras[i].model.K[static_cast<std::size_t>(k)], 1e-9);
    EXPECT_EQ(cams[i].model.image_size, s.cameras[i].model.image_size);
    EXPECT_EQ(cams[i].model.distortion.coeffs.size(), 4u);
    if (i > 0) {
      ASSERT_TRUE(cams[i].T_cn_cnm1);
      EXPECT_LT((*cams[i].T_cn_cnm1 - T[i] * T[i - 1].inverse()).norm(), 1e-9);
    }
  }
  // The file says what it is.
  EXPECT_EQ(io::ReadTextFile(dir + "/camchain.yaml").rfind("# rigrecon export", 0), 0u);
}

TEST(Export, OpenCvFilesReadBackThroughLibCameraAndFileStorage) {
  const std::string dir = Dir("opencv");
  std::vector<Eigen::Matrix4d> T;
  const ExportScene s = LoadExportScene(PerspectiveResult(dir, &T));
  WriteExport(s, "opencv", dir + "/out");
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string path = dir + "/out/cam" + std::to_string(i) + ".yaml";
    EXPECT_TRUE(camera::ReadOpenCvCalibration(path) == s.cameras[i].model);
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat K, Tm;
    fs["camera_matrix"] >> K;
    fs["T_camera_rig"] >> Tm;
    ASSERT_EQ(Tm.rows, 4);
    EXPECT_NEAR(K.at<double>(0, 2), s.cameras[i].model.K[2] - 0.5, 1e-12);  // OpenCV's pixel convention
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(Tm.at<double>(r, c), T[i](r, c), 1e-12);
    }
    EXPECT_EQ(static_cast<std::string>(fs["rigrecon_camera_id"]), "cam" + std::to_string(i));
  }
}

TEST(Export, RosCameraInfoAndTransformsReadBack) {
  const std::string dir = Dir("ros");
  std::vector<Eigen::Matrix4d> T;
  const ExportScene s = LoadExportScene(PerspectiveResult(dir, &T));
  WriteExport(s, "ros", dir + "/out");
  const YAML::Node tf = YAML::LoadFile(dir + "/out/tf.yaml");
  ASSERT_EQ(tf["transforms"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto info = camera::ReadRosCameraInfo(dir + "/out/cam" + std::to_string(i) + ".yaml");
    EXPECT_EQ(info.camera_name, "cam" + std::to_string(i));
    // camera_info's plumb_bob has 5 coefficients: the 4 of the model and k3 = 0.
    EXPECT_EQ(info.model.K, s.cameras[i].model.K);
    EXPECT_EQ(info.model.image_size, s.cameras[i].model.image_size);
    EXPECT_EQ(info.model.distortion.model, s.cameras[i].model.distortion.model);
    std::vector<double> coeffs = s.cameras[i].model.distortion.coeffs;
    coeffs.resize(info.model.distortion.coeffs.size(), 0.0);
    EXPECT_EQ(info.model.distortion.coeffs, coeffs);
    const YAML::Node tr = tf["transforms"][i]["transform"];
    const Eigen::Quaterniond q(tr["rotation"]["w"].as<double>(), tr["rotation"]["x"].as<double>(),
                               tr["rotation"]["y"].as<double>(), tr["rotation"]["z"].as<double>());
    Eigen::Matrix4d T_rig_camera = Eigen::Matrix4d::Identity();
    T_rig_camera.topLeftCorner<3, 3>() = q.toRotationMatrix();
    T_rig_camera.topRightCorner<3, 1>() << tr["translation"]["x"].as<double>(), tr["translation"]["y"].as<double>(),
        tr["translation"]["z"].as<double>();
    EXPECT_LT((T_rig_camera * T[i] - Eigen::Matrix4d::Identity()).norm(), 1e-9);
    EXPECT_EQ(tf["transforms"][i]["header"]["frame_id"].as<std::string>(), "rig");
  }
}

// COLMAP's text model, checked against the grammar of its documentation (colmap.github.io/format.html):
// cameras "ID MODEL W H PARAMS[]" with the model's parameter count, images two lines each with a unit
// quaternion and a known camera, points "ID X Y Z R G B ERROR [IMAGE_ID POINT2D_IDX]*".
TEST(Export, ColmapTextModelFollowsTheGrammar) {
  const std::string dir = Dir("colmap");
  std::vector<Eigen::Matrix4d> T;
  const ExportScene s = LoadExportScene(PerspectiveResult(dir, &T));
  WriteExport(s, "colmap", dir + "/out");
  const std::map<std::string, int> params = {{"PINHOLE", 4}, {"OPENCV", 8}, {"FULL_OPENCV", 12}, {"OPENCV_FISHEYE", 8}};
  auto data_lines = [](const std::string& path) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) {
      if (l.empty() || l[0] != '#') lines.push_back(l);
    }
    return lines;
  };
  std::set<int> camera_ids;
  for (const auto& l : data_lines(dir + "/out/cameras.txt")) {
    if (l.empty()) continue;
    std::istringstream in(l);
    int id, w, h;
    std::string model;
    ASSERT_TRUE(in >> id >> model >> w >> h) << l;
    std::vector<double> p;
    for (double v; in >> v;) p.push_back(v);
    ASSERT_TRUE(params.count(model)) << model;
    EXPECT_EQ(static_cast<int>(p.size()), params.at(model)) << l;
    EXPECT_EQ(model, "OPENCV");
    EXPECT_DOUBLE_EQ(p[2], 320.5);  // COLMAP's convention is rigrecon's: no half-pixel shift
    camera_ids.insert(id);
  }
  EXPECT_EQ(camera_ids.size(), 3u);
  const auto images = data_lines(dir + "/out/images.txt");
  ASSERT_EQ(images.size(), 6u);  // two lines per image (the POINTS2D line empty)
  for (std::size_t i = 0; i < images.size(); i += 2) {
    std::istringstream in(images[i]);
    int id, cam;
    double qw, qx, qy, qz, tx, ty, tz;
    std::string name;
    ASSERT_TRUE(in >> id >> qw >> qx >> qy >> qz >> tx >> ty >> tz >> cam >> name) << images[i];
    EXPECT_NEAR(qw * qw + qx * qx + qy * qy + qz * qz, 1.0, 1e-12);
    EXPECT_TRUE(camera_ids.count(cam));
    const Eigen::Matrix3d R = Eigen::Quaterniond(qw, qx, qy, qz).toRotationMatrix();
    EXPECT_LT((R - T[i / 2].topLeftCorner<3, 3>()).norm(), 1e-9);
    EXPECT_NEAR(tz, T[i / 2](2, 3), 1e-12);
  }
  const auto points = data_lines(dir + "/out/points3D.txt");
  EXPECT_EQ(points.size(), 15u);
  for (const auto& l : points) {
    std::istringstream in(l);
    int id, r, g, b;
    double x, y, z, err;
    ASSERT_TRUE(in >> id >> x >> y >> z >> r >> g >> b >> err) << l;
    EXPECT_TRUE(r >= 0 && r <= 255 && g >= 0 && g <= 255 && b >= 0 && b <= 255);
  }
}

TEST(Export, PlyHasUnitsAndColoursAndTagSizeScalesIt) {
  const std::string dir = Dir("ply");
  std::vector<Eigen::Matrix4d> T;
  ExportScene s = LoadExportScene(PerspectiveResult(dir, &T));
  EXPECT_NEAR(ScaleToTagSize(&s, 0.08), 0.04, 1e-12);  // edge 2 units -> 0.08 m
  WriteExport(s, "ply", dir + "/p.ply");
  const std::string text = io::ReadTextFile(dir + "/p.ply");
  EXPECT_NE(text.find("comment units: m (scaled"), std::string::npos);
  EXPECT_NE(text.find("element vertex 15"), std::string::npos);
  EXPECT_NE(text.find("cam1=60,180,75"), std::string::npos);
  EXPECT_NE(text.find("0.04 0.04 0 "), std::string::npos) << text;  // corner 3:2 at (1, 1, 0) * 0.04
}

TEST(Export, AffineResultsAreExportedAsWhatTheyAre) {
  const std::string dir = Dir("affine");
  Json j = {{"format", "rigrecon.planar_result/1"}, {"status", "OK"}, {"frames", Json::array()}};
  Eigen::Matrix<double, 2, 4> P;
  P << 0, 40, 0, 320, 0, 0, -40, 240;
  j["cameras"].push_back({{"id", "cam0"}, {"P", MatrixJson(P)}, {"rho", 40.0}, {"points", {{"1:0", {0.5, 0.5, 0}}}}});
  io::WriteTextFile(dir + "/affine.json", j.dump());
  const ExportScene s = LoadExportScene(dir + "/affine.json");
  EXPECT_TRUE(s.all_affine());
  for (const char* f : {"kalibr", "ros", "colmap"}) {
    try {
      WriteExport(s, f, dir + "/x");
      ADD_FAILURE() << f << " accepted an affine result";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("no affine camera model"), std::string::npos) << e.what();
    }
  }
  WriteExport(s, "opencv", dir + "/cv");
  cv::FileStorage fs(dir + "/cv/cam0.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat Pm;
  fs["P_affine"] >> Pm;
  ASSERT_EQ(Pm.rows, 2);
  EXPECT_DOUBLE_EQ(Pm.at<double>(1, 2), -40);
  EXPECT_EQ(static_cast<std::string>(fs["rigrecon_model"]), "affine");
  EXPECT_NE(static_cast<std::string>(fs["rigrecon_note"]).find("not a pinhole camera"), std::string::npos);
  EXPECT_THROW(camera::ReadOpenCvCalibration(dir + "/cv/cam0.yaml"), InputError);  // no camera_matrix: not pinhole
  WriteExport(s, "ply", dir + "/a.ply");
  EXPECT_NE(io::ReadTextFile(dir + "/a.ply").find("comment units: unscaled"), std::string::npos);
}

TEST(Export, RqDecompositionRecoversKRt) {
  const Eigen::Matrix4d T = Pose(0.9, Eigen::Vector3d(0.3, -1, 4));
  Eigen::Matrix3d K;
  K << 700, 0, 330, 0, 710, 250, 0, 0, 1;
  Eigen::Matrix<double, 3, 4> P = K * T.topRows<3>();
  for (double scale : {1.0, -3.5, 1e-4}) {
    Eigen::Matrix3d Ke, Re;
    Eigen::Vector3d te;
    ASSERT_TRUE(DecomposeProjection(scale * P, &Ke, &Re, &te));
    EXPECT_LT((Ke - K).norm(), 1e-8);
    EXPECT_LT((Re - T.topLeftCorner<3, 3>()).norm(), 1e-10);
    EXPECT_LT((te - T.topRightCorner<3, 1>()).norm(), 1e-10);
  }
  Eigen::Matrix<double, 3, 4> singular = P;
  singular.col(2) = singular.col(1);
  Eigen::Matrix3d a, b;
  Eigen::Vector3d c;
  EXPECT_FALSE(DecomposeProjection(singular, &a, &b, &c));
}

TEST(Export, RefplaneViewsBecomeCamerasAndImages) {
  const std::string dir = Dir("refplane");
  Eigen::Matrix3d K;
  K << 700, 0, 330, 0, 710, 250, 0, 0, 1;
  // Written by the one writer of the format (refplane_result_io.h), read back through the one reader.
  refplane::RefPlaneResult r;
  r.status = refplane::Status::kOk;
  r.frame_kind = refplane::FrameKind::kMetric;
  r.reference = {"0:0", "0:1", "0:2", "0:3"};
  r.points["5:0"] = Eigen::Vector3d(0.1, 0.2, 0.3);
  for (int v = 0; v < 4; ++v) {
    const Eigen::Matrix4d T = Pose(0.4 * (v % 2), Eigen::Vector3d(0, 0, 3 + v % 2));
    refplane::ViewResult view;
    view.input_index = v;
    view.camera = "cam" + std::to_string(v % 2);
    view.utime = 1000 * v;
    view.P = 2.0 * K * T.topRows<3>();
    view.center = -T.topLeftCorner<3, 3>().transpose() * T.topRightCorner<3, 1>();
    r.views.push_back(view);
  }
  refplane::WriteRefPlaneResult(r, dir + "/r.json");
  const ExportScene s = LoadExportScene(dir + "/r.json");
  EXPECT_EQ(s.model, "metric");
  EXPECT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.views.size(), 4u);
  EXPECT_NEAR(s.cameras[1].model.K[0], 700, 1e-8);
  EXPECT_THROW(WriteExport(s, "colmap", dir + "/c"), InputError);  // no image size without --observations
}

}  // namespace
}  // namespace rigrecon::exporter
