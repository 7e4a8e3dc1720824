#include "exporter/export_scene.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "common/check.h"
#include "io/json_util.h"
#include "planar/planar_result_io.h"
#include "refplane/refplane_result_io.h"
#include "io/observations.h"

namespace rigrecon::exporter {
namespace {

using Json = nlohmann::json;

// R(axis, angle) of docs/math.md §A.0 (right-handed rotation about the unit axis).
Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

void ImageSizesFromObservations(const std::string& path, ExportScene* s) {
  if (path.empty()) return;
  const io::Observations obs = io::ReadObservations(path);
  for (auto& c : s->cameras) {
    const io::CameraInfo* info = obs.FindCamera(c.id);
    if (info && info->width > 0 && c.model.image_size[0] == 0) c.model.image_size = {info->width, info->height};
  }
}

// A planar result, read by the one reader (planar::ParsePlanarResult, docs/formats.md).
void LoadPlanar(const planar::PlanarResult& r, const std::string& what, ExportScene* s) {
  const bool perspective = r.model == planar::PlanarCameraModel::kPerspective;
  s->model = perspective ? "perspective" : "affine";
  const planar::PlanarMotionSolution& sol = r.solution;
  // The first frame's pose places the object points in the rig frame (X_rig = R(axis, a0) s + V t0).
  Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t0 = Eigen::Vector3d::Zero();
  if (sol.num_frames() > 0) {
    R0 = AxisRotation(sol.axis, sol.angle[0]);
    t0 = sol.plane_basis * sol.t.col(0);
  }
  if (sol.cameras.empty()) throw InputError(what + ": no cameras");
  for (const planar::PlanarCameraSolution& pc : sol.cameras) {
    ExportCamera c;
    c.id = pc.id;
    if (perspective && pc.perspective) {
      c.model = pc.perspective->intrinsics;
      c.T_camera_rig = pc.perspective->T_camera_rig;
    } else {
      c.affine = true;
      c.P_affine = pc.P;
      c.rho = pc.rho > 0 ? pc.rho : pc.P.row(0).leftCols<3>().norm();
    }
    const int index = static_cast<int>(s->cameras.size());
    for (std::size_t n = 0; n < pc.point_ids.size(); ++n) {
      ExportPoint p;
      p.id = pc.point_ids[n];
      p.X_object = pc.points.col(static_cast<Eigen::Index>(n));
      p.X_rig = R0 * p.X_object + t0;
      p.camera = index;
      s->points.push_back(p);
    }
    s->cameras.push_back(std::move(c));
    s->views.push_back({index, 0, s->cameras.back().T_camera_rig, s->cameras.back().id});
  }
  if (!perspective) {
    s->units = "unscaled (the affine planar solution is known up to scale, docs/math.md §A.9)";
    s->note = "affine cameras (scaled orthographic, Angst & Pollefeys): each camera is P (2x4, px <- rig frame), not a "
              "pinhole camera; its position along the viewing direction is not determined";
  } else {
    s->units = r.units.empty() || r.units == "arbitrary" ? "unscaled (docs/math.md §A.9)" : r.units;
    s->note = "perspective planar result: T_camera_rig maps rig-frame points into the camera's optical frame; each "
              "camera's translation along the motion axis is not observable";
  }
}

// A reference-plane result, read by the one reader (refplane::ParseRefPlaneResult, docs/formats.md).
void LoadRefplane(const refplane::RefPlaneResult& r, const std::string& what, const std::string& obs_path,
                  ExportScene* s) {
  const bool metric = r.frame_kind == refplane::FrameKind::kMetric;
  s->model = metric ? "metric" : "projective";
  std::optional<io::Observations> obs;
  if (!obs_path.empty()) obs = io::ReadObservations(obs_path);
  if (r.views.empty()) throw InputError(what + ": no views");
  std::map<std::string, int> camera_index;
  for (std::size_t vi = 0; vi < r.views.size(); ++vi) {
    const refplane::ViewResult& v = r.views[vi];
    const std::string vw = what + ": views[" + std::to_string(vi) + "]";
    if (v.camera.empty()) throw InputError(vw + ": no camera");
    Eigen::Matrix3d K, R;
    Eigen::Vector3d t;
    if (!DecomposeProjection(v.P, &K, &R, &t)) throw InputError(vw + ": P is singular");
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R;
    T.topRightCorner<3, 1>() = t;
    auto it = camera_index.find(v.camera);
    if (it == camera_index.end()) {
      ExportCamera c;
      c.id = v.camera;
      c.model.K = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
      c.T_camera_rig = T;
      if (obs) {
        const io::CameraInfo* info = obs->FindCamera(v.camera);
        if (info && info->width > 0) c.model.image_size = {info->width, info->height};
      }
      it = camera_index.emplace(v.camera, static_cast<int>(s->cameras.size())).first;
      s->cameras.push_back(c);
    }
    s->views.push_back({it->second, v.utime, T, v.camera + "/" + std::to_string(v.utime)});
  }
  for (const auto& [id, X] : r.points) {
    ExportPoint p;
    p.id = id;
    p.X_object = p.X_rig = X;
    s->points.push_back(p);
  }
  s->units = metric ? "reference-square units (metric frame)"
                    : "projective (the reconstruction frame is known up to a 3-D homography)";
  s->note = metric
                ? "reference-plane result in a metric frame: K, R, t from P = K [R | t] per view"
                : "reference-plane result in a PROJECTIVE frame: K, R, t come from an RQ decomposition of each view's P "
                  "and are what a Euclidean camera would need to produce P in that frame, not the true intrinsics "
                  "and pose (solve with --metric for those)";
}

}  // namespace

bool ExportScene::all_affine() const {
  return std::all_of(cameras.begin(), cameras.end(), [](const ExportCamera& c) { return c.affine; });
}
bool ExportScene::any_affine() const {
  return std::any_of(cameras.begin(), cameras.end(), [](const ExportCamera& c) { return c.affine; });
}

bool DecomposeProjection(const Eigen::Matrix<double, 3, 4>& P_in, Eigen::Matrix3d* K, Eigen::Matrix3d* R,
                         Eigen::Vector3d* t) {
  Eigen::Matrix<double, 3, 4> P = P_in;
  Eigen::Matrix3d M = P.leftCols<3>();
  const double det = M.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-300) return false;
  if (det < 0) P = -P, M = -M;
  // RQ from QR: with J the row reversal, (J M)^T = Q U  =>  M = (J U^T J) (J Q^T).
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J(0, 2) = J(1, 1) = J(2, 0) = 1;
  Eigen::HouseholderQR<Eigen::Matrix3d> qr((J * M).transpose());
  const Eigen::Matrix3d Q = qr.householderQ();
  const Eigen::Matrix3d U = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d k = J * U.transpose() * J, r = J * Q.transpose();
  const Eigen::Vector3d sign(k(0, 0) < 0 ? -1 : 1, k(1, 1) < 0 ? -1 : 1, k(2, 2) < 0 ? -1 : 1);
  k = k * sign.asDiagonal();
  r = sign.asDiagonal() * r;
  if (r.determinant() < 0) return false;  // cannot happen with det(M) > 0 and a positive diagonal
  const double s = k(2, 2);
  *K = k / s;
  *R = r;
  *t = K->inverse() * (P.col(3) / s);
  return K->allFinite() && R->allFinite() && t->allFinite();
}

ExportScene LoadExportScene(const std::string& result_path, const std::string& observations_path) {
  const Json j = io::ParseJson(io::ReadTextFile(result_path), result_path);
  ExportScene s;
  s.source_format = j.value("format", std::string());
  if (s.source_format == "rigrecon.planar_result/1") {
    LoadPlanar(planar::ParsePlanarResult(io::ReadTextFile(result_path), result_path), result_path, &s);
    ImageSizesFromObservations(observations_path, &s);
  } else if (s.source_format == "rigrecon.refplane_result/1") {
    LoadRefplane(refplane::ParseRefPlaneResult(io::ReadTextFile(result_path), result_path), result_path,
                 observations_path, &s);
  } else {
    throw InputError(result_path + ": not a rigrecon result (format '" + s.source_format +
                     "'; expected rigrecon.planar_result/1 or rigrecon.refplane_result/1)");
  }
  const std::string status = j.value("status", std::string("OK"));
  if (status != "OK") s.note += "; the result's status is " + status + ", not OK";
  return s;
}

double ScaleToTagSize(ExportScene* scene, double tag_size) {
  if (!(tag_size > 0) || !std::isfinite(tag_size)) throw InputError("--tag-size must be positive");
  std::map<std::pair<int, std::string>, std::map<int, Eigen::Vector3d>> corners;  // (camera, tag) -> k -> X
  for (const auto& p : scene->points) {
    const auto colon = p.id.find(':');
    if (colon == std::string::npos || p.id.size() != colon + 2 || p.id[colon + 1] < '0' || p.id[colon + 1] > '3') continue;
    corners[{p.camera, p.id.substr(0, colon)}][p.id[colon + 1] - '0'] = p.X_object;
  }
  std::vector<double> edges;
  for (const auto& [key, c] : corners) {
    if (c.size() != 4) continue;
    for (int k = 0; k < 4; ++k) edges.push_back((c.at(k) - c.at((k + 1) % 4)).norm());
  }
  if (edges.empty()) throw InputError("--tag-size: no tag with all four corners in the result");
  std::nth_element(edges.begin(), edges.begin() + static_cast<long>(edges.size() / 2), edges.end());
  const double median = edges[edges.size() / 2];
  if (!(median > 0)) throw InputError("--tag-size: the tags' squares have no size in the result");
  const double s = tag_size / median;
  for (auto& p : scene->points) p.X_object *= s, p.X_rig *= s;
  for (auto& c : scene->cameras) {
    c.T_camera_rig.topRightCorner<3, 1>() *= s;
    if (c.affine) c.P_affine.leftCols<3>() /= s, c.rho /= s;
  }
  for (auto& v : scene->views) v.T_camera_rig.topRightCorner<3, 1>() *= s;
  scene->units = "m (scaled so that the tags' edges are " + std::to_string(tag_size) + " m)";
  return s;
}

}  // namespace rigrecon::exporter
