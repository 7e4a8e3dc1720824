#include "refplane/refplane_weighting.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/Dense>

#include "common/check.h"

namespace rigrecon::refplane {

void LensWeightingOptions::Check() const {
  if (!(pixel_sigma > 0) || !std::isfinite(pixel_sigma))
    throw InputError("lens weighting: pixel_sigma must be positive and finite");
  for (const auto& [id, s] : camera_sigma)
    if (!(s > 0) || !std::isfinite(s))
      throw InputError("lens weighting: sigma of camera '" + id + "' must be positive and finite");
}

namespace {

double CameraSigma(const LensWeightingOptions& o, const std::string& camera) {
  auto it = o.camera_sigma.find(camera);
  return it == o.camera_sigma.end() ? o.pixel_sigma : it->second;
}

// (A A^T)^(-1/2) for a 2x2 A (docs/math.md §B.13): symmetric, via the eigen-decomposition of A A^T.
Eigen::Matrix2d InverseSqrtGram(const Eigen::Matrix2d& a) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(a * a.transpose());
  const Eigen::Vector2d d = eig.eigenvalues().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  return eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
}

// Homogeneous estimate of point `id` in `result` (finite points W = 1, plane points W = 0).
const Eigen::Vector4d* FindPoint(const RefPlaneResult& r, const std::string& id, Eigen::Vector4d* buf) {
  if (auto it = r.points.find(id); it != r.points.end()) {
    *buf = it->second.homogeneous();
    return buf;
  }
  if (auto it = r.plane_points.find(id); it != r.plane_points.end()) {
    *buf << it->second, 0.0;
    return buf;
  }
  return nullptr;
}

// Sum of squared raw-pixel residuals and their count, per view of the result.
template <typename F>
void ForEachRawResidual(const RefPlaneResult& result, const std::vector<View>& views, bool include_reference, F&& f) {
  const std::set<std::string> refs(result.reference.begin(), result.reference.end());
  for (const ViewResult& v : result.views) {
    if (v.input_index < 0 || v.input_index >= static_cast<int>(views.size())) continue;
    const View& in = views[v.input_index];
    for (const auto& [id, x] : in.points) {
      if (!include_reference && refs.count(id)) continue;
      Eigen::Vector4d buf;
      const Eigen::Vector4d* X = FindPoint(result, id, &buf);
      if (X == nullptr) continue;
      const Eigen::Vector3d y = v.P * *X;
      auto raw = in.distorted_points.find(id);
      if (in.lens && raw != in.distorted_points.end()) {
        const camera::CameraModel& lens = *in.lens;
        const Eigen::Vector2d xy((y[0] / y[2] - lens.K[2]) / lens.K[0], (y[1] / y[2] - lens.K[3]) / lens.K[1]);
        f(in.camera, (lens.ProjectNormalised(xy) - raw->second).squaredNorm());
      } else {
        f(in.camera, (y.head<2>() / y[2] - x).squaredNorm());
      }
    }
  }
}

}  // namespace

std::vector<View> UndistortViews(const std::vector<View>& views, const std::map<std::string, camera::CameraModel>& lenses,
                                 const LensWeightingOptions& options, LensWeightingSummary* summary) {
  LensWeightingSummary local;
  LensWeightingSummary& s = summary ? *summary : local;
  s = {};
  std::map<std::string, camera::Undistorter> undistorters;
  for (const auto& [id, model] : lenses) undistorters.emplace(id, camera::Undistorter(model));
  std::vector<View> out;
  out.reserve(views.size());
  for (const View& v : views) {
    View u = v;
    const double ratio = options.pixel_sigma / CameraSigma(options, v.camera);
    auto und = undistorters.find(v.camera);
    if (und == undistorters.end()) {
      // No model: pixels as given, only the per-camera noise scale (W = sigma_0 / sigma_c I).
      if (options.whiten && ratio != 1.0)
        for (const auto& [id, x] : v.points) u.whitening[id] = ratio * Eigen::Matrix2d::Identity();
      out.push_back(std::move(u));
      continue;
    }
    const camera::CameraModel& lens = und->second.model();
    u.points.clear();
    u.whitening.clear();
    u.distorted_points = v.points;
    u.lens = lens;
    if (!u.K) u.K = (Eigen::Matrix3d() << lens.K[0], 0, lens.K[2], 0, lens.K[1], lens.K[3], 0, 0, 1).finished();
    const Eigen::Matrix2d f = Eigen::Vector2d(lens.K[0], lens.K[1]).asDiagonal();
    for (const auto& [id, uv] : v.points) {
      ++s.num_observations;
      Eigen::Matrix2d j_xy_uv;
      const camera::UnprojectResult r = und->second.Unproject(uv, &j_xy_uv);
      if (!r.ok()) {
        s.dropped.push_back(v.camera + "/" + std::to_string(v.utime) + "/" + id + ": " +
                            camera::UnprojectStatusName(r.status));
        u.distorted_points.erase(id);
        continue;
      }
      ++s.num_undistorted;
      u.points[id] = f * r.xy + Eigen::Vector2d(lens.K[2], lens.K[3]);  // x = K_lens xy
      const Eigen::Matrix2d a = f * j_xy_uv;                          // d x / d uv (2x2)
      s.max_noise_gain = std::max(s.max_noise_gain, Eigen::JacobiSVD<Eigen::Matrix2d>(a).singularValues()[0]);
      if (options.whiten) u.whitening[id] = ratio * InverseSqrtGram(a);
    }
    out.push_back(std::move(u));
  }
  return out;
}

std::map<std::string, camera::CameraModel> LensesFromObservations(const io::Observations& obs) {
  std::map<std::string, camera::CameraModel> out;
  for (const io::CameraInfo& c : obs.cameras) {
    const std::optional<camera::CameraModel> m = c.Model();
    if (m && m->HasDistortion()) out[c.id] = *m;
  }
  return out;
}

double RawPixelRms(const RefPlaneResult& result, const std::vector<View>& views, bool include_reference) {
  double sum = 0;
  int cnt = 0;
  ForEachRawResidual(result, views, include_reference, [&](const std::string&, double r2) {
    sum += r2;
    ++cnt;
  });
  return cnt > 0 ? std::sqrt(sum / cnt) : 0.0;
}

std::map<std::string, double> EstimateCameraSigma(const RefPlaneResult& result, const std::vector<View>& views) {
  std::map<std::string, std::pair<double, int>> acc;
  int total = 0;
  ForEachRawResidual(result, views, /*include_reference=*/true, [&](const std::string& cam, double r2) {
    acc[cam].first += r2;
    ++acc[cam].second;
    ++total;
  });
  const int params = 3 * (static_cast<int>(result.points.size() + result.plane_points.size()) +
                          static_cast<int>(result.views.size())) - 4;
  const double dof = 2.0 * total > params ? std::sqrt(2.0 * total / (2.0 * total - params)) : 1.0;
  std::map<std::string, double> out;
  for (const auto& [cam, a] : acc) out[cam] = std::sqrt(a.first / (2.0 * a.second)) * dof;
  return out;
}

}  // namespace rigrecon::refplane
