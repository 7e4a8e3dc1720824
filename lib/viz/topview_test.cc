#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/check.h"
#include "io/json_util.h"
#include "planar/planar_result_io.h"
#include "viz/topview.h"

namespace rigrecon::viz {
namespace {

namespace fs = std::filesystem;

// Ground truth: a point set moving with angle(f), t(f); estimate: the same motion seen through a 2-D
// similarity with scale 0.5, rotation 0.7 rad and (optionally) a mirror, as the factorization's gauge allows.
struct Fixture {
  io::GroundTruth gt;
  nlohmann::json est;
};

Fixture Make(bool mirror) {
  Fixture fx;
  fx.gt.object_points = {{"1:0", {0.1, 0.0, 0.2}}, {"1:1", {-0.1, 0.05, 0.1}}, {"2:c", {0.0, -0.1, 0.3}}};
  const double s = 0.5, phi = 0.7;
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(phi).toRotationMatrix();
  const Eigen::Matrix2d M = mirror ? Eigen::Matrix2d(Eigen::Vector2d(1, -1).asDiagonal()) : Eigen::Matrix2d::Identity();
  fx.est = {{"format", "rigrecon.planar_result/1"}, {"status", "OK"}, {"axis", {0, 0, 1}},
            {"plane_basis", {{1, 0}, {0, 1}, {0, 0}}}, {"frames", nlohmann::json::array()}};
  nlohmann::json pts;
  for (const auto& [id, p] : fx.gt.object_points) {
    const Eigen::Vector2d q = s * M * R * p.head<2>();
    pts[id] = {q.x(), q.y(), s * p.z()};
  }
  // cam0 looks along world +y (down by 0.3 rad); the estimate's camera sees the same world through the gauge.
  const double el = 0.3;
  const Eigen::Vector3d look(0, std::cos(el), -std::sin(el));
  io::TruthCamera cam;
  cam.id = "cam0";
  Eigen::Matrix3d Rcw;
  Rcw.row(2) = look.transpose();
  Rcw.row(0) = Eigen::Vector3d(1, 0, 0).transpose();
  Rcw.row(1) = Rcw.row(2).cross(Rcw.row(0));
  cam.T_camera_world = Eigen::Matrix4d::Identity();
  cam.T_camera_world->block<3, 3>(0, 0) = Rcw;
  cam.T_camera_world->block<3, 1>(0, 3) = -Rcw * Eigen::Vector3d(0, -20, 6);
  cam.K = Eigen::Vector4d(1000, 1000, 320, 240);
  fx.gt.cameras.push_back(cam);
  // Estimated affine rows: world' = s M R world (in plane), so rows p' = p (s M R)^-1 in plane; height kept.
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  G.block<2, 2>(0, 0) = s * M * R;
  G(2, 2) = s;
  const Eigen::Matrix<double, 2, 3> C = 50 * Rcw.topRows<2>().eval() * G.inverse();
  fx.est["cameras"] = {{{"id", "cam0"}, {"P", {{C(0, 0), C(0, 1), C(0, 2), 0}, {C(1, 0), C(1, 1), C(1, 2), 0}}}, {"points", pts}}};
  for (int f = 0; f < 50; ++f) {
    const double a = 1.5 * std::sin(0.2 * f);
    const Eigen::Vector2d t(std::cos(0.1 * f), 0.5 * std::sin(0.23 * f));
    io::TruthObjectFrame fr;
    fr.utime = 1000 * f;
    fr.angle = a;
    fr.t = t;
    fr.T_world_object.block<3, 3>(0, 0) = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    fr.T_world_object.block<2, 1>(0, 3) = t;
    fx.gt.object_frames.push_back(fr);
    // Estimate: object frame s' = sMR s, world x' = sMR x  =>  angle' = det(M) a, t' = s M R t.
    const Eigen::Vector2d te = s * M * R * t;
    fx.est["frames"].push_back({{"utime", 1000 * f}, {"angle", mirror ? -a : a}, {"t", {te.x(), te.y()}}});
  }
  return fx;
}

TEST(TopView, FitsTheGaugeAndWritesFiles) {
  for (bool mirror : {false, true}) {
    Fixture fx = Make(mirror);
    const fs::path dir = fs::temp_directory_path() / ("rigrecon_viz_test_" + std::to_string(mirror));
    fs::create_directories(dir);
    io::WriteTextFile((dir / "r.json").string(), fx.est.dump());
    const planar::PlanarResult track = planar::ReadPlanarResult((dir / "r.json").string());
    const TopViewStats st = RenderTopView(track, &fx.gt, {}, (dir / "top.png").string());
    EXPECT_EQ(st.frames_compared, 50);
    EXPECT_LT(st.trajectory_rms, 1e-9);
    EXPECT_NEAR(st.trajectory_scale, 2.0, 1e-9);
    EXPECT_EQ(st.mirrored, mirror);
    ASSERT_EQ(st.camera_direction_error_deg.count("cam0"), 1u);
    EXPECT_LT(st.camera_direction_error_deg.at("cam0"), 1e-6);
    EXPECT_GT(fs::file_size(dir / "top.png"), 1000u);
    WritePly(track, (dir / "p.ply").string());
    std::ifstream ply(dir / "p.ply");
    std::string all((std::istreambuf_iterator<char>(ply)), {});
    EXPECT_NE(all.find("element vertex 3"), std::string::npos);
    fs::remove_all(dir);
  }
}

TEST(TopView, RejectsOtherFormats) {
  const fs::path p = fs::temp_directory_path() / "rigrecon_viz_bad.json";
  io::WriteTextFile(p.string(), R"({"format":"rigrecon.observations/1"})");
  EXPECT_THROW(planar::ReadPlanarResult(p.string()), InputError);
  fs::remove(p);
}

}  // namespace
}  // namespace rigrecon::viz
