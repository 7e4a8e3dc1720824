#include "refplane/refplane_vanishing_io.h"

#include <Eigen/Dense>

#include "common/check.h"
#include "io/json_util.h"
#include "refplane/refplane_geometry.h"

namespace rigrecon::refplane {

using io::Json;

namespace {
constexpr const char* kFormat = "rigrecon.vanishing_points/1";

Eigen::Vector2d Point2(const Json& j, const std::string& what) {
  const Eigen::VectorXd v = io::JsonToVector(j, 2, what);
  return Eigen::Vector2d(v[0], v[1]);
}
}  // namespace

Eigen::Vector3d VanishingPointFromSegments(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& segments,
                                           const std::string& what) {
  if (segments.size() < 2) throw InputError(what + ": need >= 2 line segments, got " + std::to_string(segments.size()));
  std::vector<Eigen::Vector2d> pts;
  for (const auto& [a, b] : segments) pts.push_back(a), pts.push_back(b);
  const Eigen::Matrix3d t = HartleyNormalization(pts);
  Eigen::MatrixXd a(segments.size(), 3);
  for (size_t k = 0; k < segments.size(); ++k) {
    const Eigen::Vector3d l = (t * segments[k].first.homogeneous()).cross(t * segments[k].second.homogeneous());
    if (!(l.norm() > 1e-12)) throw InputError(what + ": segment " + std::to_string(k) + " has equal end points");
    a.row(k) = l.normalized().transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector3d v = t.inverse() * svd.matrixV().col(2);
  return v.normalized();
}

std::vector<VanishingPointsEntry> ParseVanishingPoints(const std::string& text, const std::string& what) {
  const Json j = io::ParseJson(text, what);
  io::RequireFormat(j, kFormat, what);
  std::vector<VanishingPointsEntry> out;
  try {
    int k = 0;
    for (const Json& vj : j.at("views")) {
      const std::string w = what + " view " + std::to_string(k++);
      VanishingPointsEntry e;
      e.camera = vj.at("camera").get<std::string>();
      e.utime = vj.value("utime", int64_t{0});
      Eigen::Vector3d* dst[3] = {&e.vp.x, &e.vp.y, &e.vp.z};
      const char* axis[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a) {
        if (vj.contains(axis[a])) {
          *dst[a] = io::JsonToVector(vj[axis[a]], 3, w + " " + axis[a]);
        } else if (vj.contains("lines") && vj["lines"].contains(axis[a])) {
          std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> seg;
          for (const Json& s : vj["lines"][axis[a]]) {
            if (!s.is_array() || s.size() != 2) throw InputError(w + " lines." + axis[a] + ": a segment is [[u, v], [u, v]]");
            seg.emplace_back(Point2(s[0], w), Point2(s[1], w));
          }
          *dst[a] = VanishingPointFromSegments(seg, w + " lines." + axis[a]);
        } else {
          throw InputError(w + ": no vanishing point \"" + axis[a] + "\" and no lines." + axis[a]);
        }
        if (!dst[a]->allFinite() || !(dst[a]->norm() > 0)) throw InputError(w + ": vanishing point " + axis[a] + " is not finite");
      }
      out.push_back(e);
    }
  } catch (const Json::exception& e) {
    throw InputError(what + ": " + e.what());
  }
  return out;
}

std::vector<VanishingPointsEntry> ReadVanishingPoints(const std::string& path) {
  return ParseVanishingPoints(io::ReadTextFile(path), path);
}

std::vector<VanishingPoints> MatchVanishingPoints(const std::vector<View>& views,
                                                  const std::vector<VanishingPointsEntry>& entries,
                                                  const std::string& what) {
  std::vector<VanishingPoints> out;
  for (const View& v : views) {
    const VanishingPointsEntry* found = nullptr;
    for (const VanishingPointsEntry& e : entries)
      if (e.camera == v.camera && e.utime == v.utime) found = &e;
    if (found == nullptr) {
      throw InputError(what + ": no vanishing points for view (camera " + v.camera + ", utime " +
                       std::to_string(v.utime) + ")");
    }
    out.push_back(found->vp);
  }
  return out;
}

}  // namespace rigrecon::refplane
