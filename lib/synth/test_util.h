// Test helpers for lib/synth: run libapriltag on a rendered image.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "synth/scene.h"

namespace rigrecon::synth::testing {

struct Detection {
  int id = 0;
  int hamming = 0;
  double margin = 0;
  std::array<Eigen::Vector2d, 4> corners;  // libapriltag p[0..3]
  Eigen::Vector2d center;                  // libapriltag c
};

// libapriltag with its defaults except the given decimation (tag36h11 unless `family` says otherwise).
std::vector<Detection> Detect(const cv::Mat& grey, double quad_decimate = 2.0, const std::string& family = "tag36h11");

// World-frame ground-truth points of every tag in the scene for a box pose: id "<tag>:<k>" -> p_world.
std::map<std::string, Eigen::Vector3d> WorldPoints(const Scene& scene, const Eigen::Isometry3d& T_world_object);

}  // namespace rigrecon::synth::testing
