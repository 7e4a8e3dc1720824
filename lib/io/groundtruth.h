// Ground truth JSON (`rigrecon.groundtruth/1`, docs/formats.md), written by the renderer and scene generators
// and read by rigrecon-eval.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace rigrecon::io {

struct TruthCamera {
  std::string id;
  std::string model = "perspective";  // "perspective" or "affine"
  int width = 0, height = 0;           // px
  std::optional<Eigen::Vector4d> K;    // fx, fy, cx, cy (perspective)
  std::optional<Eigen::Matrix4d> T_camera_world;       // perspective
  std::optional<Eigen::Matrix<double, 2, 4>> P_affine;  // px <- world (affine, or affine approximation)
  int64_t clock_offset_us = 0;         // camera clock minus world clock
  camera::Distortion distortion;       // lens distortion before K (perspective); JSON "distortion", absent = none
};

struct TruthObjectFrame {
  int64_t utime = 0;  // µs, world clock
  double angle = 0;   // rad about axis
  Eigen::Vector2d t = Eigen::Vector2d::Zero();  // in plane_basis
  Eigen::Matrix4d T_world_object = Eigen::Matrix4d::Identity();
};

struct GroundTruth {
  std::string units = "m";
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 3, 2> plane_basis = (Eigen::Matrix<double, 3, 2>() << 1, 0, 0, 1, 0, 0).finished();
  std::vector<TruthCamera> cameras;
  std::vector<int> object_tag_ids;
  double object_tag_size = 0;
  std::map<std::string, Eigen::Vector3d> object_points;  // object frame
  std::vector<TruthObjectFrame> object_frames;
  std::vector<int> world_tag_ids;
  std::optional<int> reference_tag;
  double world_tag_size = 0;
  std::map<std::string, Eigen::Vector3d> world_points;   // world frame

  const TruthCamera* FindCamera(const std::string& id) const;
};

GroundTruth ReadGroundTruth(const std::string& path);  // throws InputError
GroundTruth ParseGroundTruth(const std::string& json_text, const std::string& what = "ground truth");
void WriteGroundTruth(const GroundTruth& gt, const std::string& path);
std::string GroundTruthToJson(const GroundTruth& gt);

}  // namespace rigrecon::io
