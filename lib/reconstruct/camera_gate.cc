#include "reconstruct/camera_gate.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>

namespace rigrecon::reconstruct {

std::map<std::string, double> PerCameraRmsPx(const planar::PlanarMotionSolution& estimate, const io::Observations& obs) {
  std::map<int64_t, std::size_t> frame_of;
  for (std::size_t f = 0; f < estimate.utimes.size(); ++f) frame_of[estimate.utimes[f]] = f;
  std::map<std::string, std::pair<double, int>> sum;  // camera -> (sum of squared px, points)
  const Eigen::Vector3d axis = estimate.axis.normalized();
  for (const io::ObservationFrame& frame : obs.frames) {
    const auto f = frame_of.find(frame.utime);
    const planar::PlanarCameraSolution* cam = estimate.FindCamera(frame.camera);
    const auto fi = f == frame_of.end() ? 0 : static_cast<Eigen::Index>(f->second);
    if (f == frame_of.end() || cam == nullptr || fi >= estimate.angle.size() || fi >= estimate.t.cols()) continue;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(estimate.angle[fi], axis).toRotationMatrix();
    const Eigen::Vector3d shift = estimate.plane_basis * estimate.t.col(fi);
    for (const auto& [id, uv] : frame.points) {
      const std::optional<Eigen::Vector3d> s = cam->FindPoint(id);
      if (!s) continue;
      const Eigen::Vector3d X = R * *s + shift;
      const Eigen::Vector2d x = cam->P.leftCols<3>() * X + cam->P.col(3);
      auto& [ss, n] = sum[frame.camera];
      ss += (x - uv).squaredNorm();
      ++n;
    }
  }
  std::map<std::string, double> rms;
  for (const auto& [id, s] : sum) rms[id] = std::sqrt(s.first / s.second);
  return rms;
}

std::set<std::string> CameraResidualGate::Judge(const std::map<std::string, double>& rms_px) {
  std::set<std::string> gated;
  for (const auto& [id, rms] : rms_px) {
    std::deque<double>& recent = recent_[id];
    bool gate = !std::isfinite(rms);
    if (!gate && !recent.empty() && rms > options_.floor_px) {
      std::vector<double> sorted(recent.begin(), recent.end());
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
      gate = rms > options_.jump_factor * sorted[sorted.size() / 2];
    }
    if (gate) {
      gated.insert(id);
      ++gated_;
      continue;
    }
    recent.push_back(rms);
    while (recent.size() > options_.history) recent.pop_front();
  }
  return gated;
}

}  // namespace rigrecon::reconstruct
