#include "viz/topview.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "linalg/linalg.h"
#include "io/json_util.h"

namespace rigrecon::viz {
namespace {

using Eigen::Matrix2d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

Matrix3d AxisAngle(const Vector3d& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

// 2-D similarity dst ~ s R src + t (Umeyama); `reflect` allows det R = -1.
struct Similarity2 {
  Matrix2d A = Matrix2d::Identity();  // s R
  Vector2d t = Vector2d::Zero();
  double rms = 0;
  double scale = 1;
  bool mirrored = false;
  Vector2d Apply(const Vector2d& p) const { return A * p + t; }
};

Similarity2 FitSimilarity(const std::vector<Vector2d>& src, const std::vector<Vector2d>& dst, bool reflect) {
  const std::size_t n = src.size();
  Vector2d ms = Vector2d::Zero(), md = Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= static_cast<double>(n);
  md /= static_cast<double>(n);
  Matrix2d cov = Matrix2d::Zero();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    cov += (dst[i] - md) * (src[i] - ms).transpose();
    var += (src[i] - ms).squaredNorm();
  }
  const linalg::Svd svd = linalg::JacobiSvd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix2d S = Matrix2d::Identity();
  const double d = Matrix2d(svd.U * svd.V.transpose()).determinant();
  if ((d < 0) != reflect) S(1, 1) = -1;
  Similarity2 sim;
  const Matrix2d R = svd.U * S * svd.V.transpose();
  sim.scale = var > 0 ? (svd.singular_values.asDiagonal() * S).trace() / var : 1.0;
  sim.A = sim.scale * R;
  sim.t = md - sim.A * ms;
  sim.mirrored = R.determinant() < 0;
  double err = 0;
  for (std::size_t i = 0; i < n; ++i) err += (sim.Apply(src[i]) - dst[i]).squaredNorm();
  sim.rms = std::sqrt(err / static_cast<double>(std::max<std::size_t>(n, 1)));
  return sim;
}

const cv::Scalar kTruth(40, 150, 40), kEstimate(30, 30, 220), kGrid(225, 225, 225), kText(40, 40, 40);

}  // namespace

TopViewStats RenderTopView(const planar::PlanarResult& result, const io::GroundTruth* truth,
                           const TopViewOptions& options, const std::string& png_path) {
  TopViewStats stats;
  const planar::PlanarMotionSolution& est = result.solution;
  const Eigen::Matrix<double, 3, 2> V = est.plane_basis;
  // Object points the estimate knows (first camera that has an id wins).
  std::map<std::string, Vector3d> est_points;
  for (const auto& c : est.cameras)
    for (std::size_t n = 0; n < c.point_ids.size(); ++n) est_points.emplace(c.point_ids[n], c.points.col(static_cast<Eigen::Index>(n)));
  std::vector<std::string> common;
  if (truth != nullptr) {
    for (const auto& [id, p] : est_points)
      if (truth->object_points.count(id)) common.push_back(id);
  }
  if (common.empty()) {
    for (const auto& [id, p] : est_points) common.push_back(id);
  }
  Vector3d s_est = Vector3d::Zero();
  for (const auto& id : common) s_est += est_points.count(id) ? est_points.at(id) : Vector3d::Zero();
  if (!common.empty()) s_est /= static_cast<double>(common.size());
  std::vector<Vector2d> track_est;
  for (Eigen::Index f = 0; f < est.t.cols(); ++f) {
    track_est.push_back(V.transpose() * (AxisAngle(est.axis, est.angle[f]) * s_est + V * est.t.col(f)));
  }
  // Truth centroid track at the estimate's times (linear interpolation between truth frames).
  std::vector<Vector2d> track_truth_all, src, dst;
  if (truth != nullptr && !truth->object_frames.empty() && !common.empty() && truth->object_points.count(common[0])) {
    Vector3d s_gt = Vector3d::Zero();
    for (const auto& id : common) s_gt += truth->object_points.at(id);
    s_gt /= static_cast<double>(common.size());
    const auto& frames = truth->object_frames;
    const Eigen::Matrix<double, 3, 2> Vg = truth->plane_basis;
    auto at = [&](std::size_t i) {
      const Eigen::Vector4d h = frames[i].T_world_object * s_gt.homogeneous();
      return Vector2d(Vg.transpose() * h.head<3>());
    };
    for (std::size_t i = 0; i < frames.size(); ++i) track_truth_all.push_back(at(i));
    for (std::size_t f = 0; f < est.utimes.size(); ++f) {
      const int64_t u = est.utimes[f];
      auto it = std::lower_bound(frames.begin(), frames.end(), u, [](const io::TruthObjectFrame& a, int64_t v) { return a.utime < v; });
      if (it == frames.end() || (it == frames.begin() && it->utime != u)) continue;
      const std::size_t i = static_cast<std::size_t>(it - frames.begin());
      Vector2d g = at(i);
      if (it->utime != u) {
        const double w = static_cast<double>(u - frames[i - 1].utime) / static_cast<double>(it->utime - frames[i - 1].utime);
        g = (1 - w) * at(i - 1) + w * g;
      }
      src.push_back(track_est[f]);
      dst.push_back(g);
    }
  }
  Similarity2 sim;
  if (src.size() >= 3) {
    const Similarity2 a = FitSimilarity(src, dst, false), b = FitSimilarity(src, dst, true);
    sim = a.rms <= b.rms ? a : b;
    stats.trajectory_rms = sim.rms;
    stats.trajectory_scale = sim.scale;
    stats.mirrored = sim.mirrored;
    stats.frames_compared = static_cast<int>(src.size());
  }
  std::vector<Vector2d> est_aligned;
  for (const auto& p : track_est) est_aligned.push_back(sim.Apply(p));

  // Drawing frame: the trajectories fill the inner 60% of the image; cameras sit on a ring at their azimuth.
  std::vector<Vector2d> all = est_aligned;
  all.insert(all.end(), track_truth_all.begin(), track_truth_all.end());
  Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& p : all) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (all.empty()) {
    lo = Vector2d(-1, -1);
    hi = Vector2d(1, 1);
  }
  const Vector2d center = 0.5 * (lo + hi);
  const double extent = std::max({(hi - lo).maxCoeff(), 1e-9});
  const int S = options.size_px;
  const double scale = 0.6 * S / extent;
  auto px = [&](const Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(S / 2.0 + scale * (p.x() - center.x()))),
                     static_cast<int>(std::lround(S / 2.0 - scale * (p.y() - center.y()))));
  };
  cv::Mat img(S, S, CV_8UC3, cv::Scalar(255, 255, 255));
  const double grid_step = std::pow(10.0, std::floor(std::log10(extent / 2)));
  for (double g = std::floor((center.x() - S / scale) / grid_step) * grid_step; g < center.x() + S / scale; g += grid_step) {
    cv::line(img, px({g, center.y() - S / scale}), px({g, center.y() + S / scale}), kGrid, 1);
  }
  for (double g = std::floor((center.y() - S / scale) / grid_step) * grid_step; g < center.y() + S / scale; g += grid_step) {
    cv::line(img, px({center.x() - S / scale, g}), px({center.x() + S / scale, g}), kGrid, 1);
  }
  auto polyline = [&](const std::vector<Vector2d>& pts, const cv::Scalar& color, int width) {
    for (std::size_t i = 1; i < pts.size(); ++i) cv::line(img, px(pts[i - 1]), px(pts[i]), color, width, cv::LINE_AA);
  };
  polyline(track_truth_all, kTruth, 2);
  polyline(est_aligned, kEstimate, 1);
  if (!est_aligned.empty()) cv::circle(img, px(est_aligned.front()), 4, kEstimate, -1, cv::LINE_AA);

  // Cameras: truth at its azimuth with its viewing direction; the estimate's viewing direction (null vector of
  // its 2x3 block, projected on the plane, through the fitted similarity) drawn from the same place.
  const double ring = 0.42 * S / scale;
  int row = 0;
  for (const auto& cam : est.cameras) {
    Vector3d n = Vector3d(cam.P.block<1, 3>(0, 0).transpose()).cross(Vector3d(cam.P.block<1, 3>(1, 0).transpose()));
    Vector2d d_est = sim.A * (V.transpose() * n);
    Vector2d pos(0, 0);
    const io::TruthCamera* tc = truth ? truth->FindCamera(cam.id) : nullptr;
    Vector2d d_truth = Vector2d::Zero();
    if (tc != nullptr && tc->T_camera_world) {
      const Matrix3d R = tc->T_camera_world->block<3, 3>(0, 0);
      if (stats.frames_compared > 0 && n.norm() > 1e-12) {
        // Estimated direction in truth coordinates: in-plane part through the fitted rotation, height kept.
        const Vector3d nn = n.normalized();
        const Matrix2d Rot = sim.A / sim.scale;
        const Vector2d planar = Rot * (V.transpose() * nn);
        const double up = est.axis.normalized().dot(nn);
        const Vector3d g = R.row(2).transpose();
        const Eigen::Matrix<double, 3, 2> Vg = truth->plane_basis;
        const Vector3d ag = Vg.col(0).cross(Vg.col(1));
        double best = 180.0;
        for (double zsign : {1.0, -1.0}) {
          const Vector3d e = Vg * planar + zsign * up * ag;
          best = std::min(best, std::acos(std::min(1.0, std::abs(e.normalized().dot(g)))) * 180.0 / M_PI);
        }
        stats.camera_direction_error_deg[cam.id] = best;
      }
      const Vector3d C = -R.transpose() * tc->T_camera_world->block<3, 1>(0, 3);
      d_truth = truth->plane_basis.transpose() * R.row(2).transpose();
      const Vector2d c2 = truth->plane_basis.transpose() * C;
      pos = (c2 - center).normalized();
      if (d_truth.norm() > 1e-9) d_truth.normalize();
      if (d_est.dot(d_truth) < 0) d_est = -d_est;
    } else {
      if (d_est.norm() > 1e-12) pos = -d_est.normalized();
    }
    if (d_est.norm() > 1e-12) d_est.normalize();
    const Vector2d at = center + ring * pos;
    const double arrow = 0.12 * S / scale;
    if (d_truth.norm() > 0) cv::arrowedLine(img, px(at), px(at + arrow * d_truth), kTruth, 2, cv::LINE_AA, 0, 0.25);
    cv::arrowedLine(img, px(at), px(at + arrow * d_est), kEstimate, 1, cv::LINE_AA, 0, 0.25);
    std::string label = cam.id;
    if (stats.camera_direction_error_deg.count(cam.id)) {
      char b[48];
      std::snprintf(b, sizeof b, " (%.2f deg)", stats.camera_direction_error_deg.at(cam.id));
      label += b;
    }
    // Inside the image and clear of the legend (top left: 5 lines of 20 px from y = 22, about 620 px wide): a
    // label that would touch it goes just below it, a label near an edge moves in.
    int baseline = 0;
    const cv::Size ts = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline);
    cv::Point org = px(at) + cv::Point(6, -6);
    const int legend_bottom = 22 + 20 * 4 + 8;
    if (org.y - ts.height < legend_bottom && org.x < 620) org.y = std::max(org.y, legend_bottom + ts.height + 6);
    org.x = std::clamp(org.x, 4, std::max(4, S - ts.width - 4));
    org.y = std::clamp(org.y, ts.height + 4, std::max(ts.height + 4, S - baseline - 4));
    cv::putText(img, label, org, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
    ++row;
  }
  int y = 22;
  auto text = [&](const std::string& s, const cv::Scalar& color) {
    cv::putText(img, s, {12, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, color, 1, cv::LINE_AA);
    y += 20;
  };
  text(options.title.empty() ? "rigrecon top view (motion plane)" : options.title, kText);
  text("estimate (" + std::string(planar::StatusName(result.status)) + ", " + std::to_string(est.t.cols()) + " frames)",
       kEstimate);
  if (truth) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "ground truth; trajectory RMS %.4g %s after 2-D similarity%s", stats.trajectory_rms,
                  truth->units.c_str(), stats.mirrored ? " (mirrored)" : "");
    text(buf, kTruth);
  }
  text("cameras drawn at their azimuth, not to scale; arrows = viewing direction", kText);
  char buf[64];
  std::snprintf(buf, sizeof buf, "grid %.3g %s", grid_step, truth ? truth->units.c_str() : "units");
  text(buf, kText);
  if (!cv::imwrite(png_path, img)) throw InputError("cannot write '" + png_path + "'");
  return stats;
}

void WritePly(const planar::PlanarResult& result, const std::string& ply_path) {
  const planar::PlanarMotionSolution& est = result.solution;
  static const unsigned char kColors[8][3] = {{230, 25, 75}, {60, 180, 75}, {0, 130, 200}, {245, 130, 48},
                                              {145, 30, 180}, {70, 240, 240}, {240, 50, 230}, {128, 128, 0}};
  std::size_t n = 0;
  for (const auto& c : est.cameras) n += c.point_ids.size();
  std::ofstream out(ply_path);
  if (!out) throw InputError("cannot write '" + ply_path + "'");
  out << "ply\nformat ascii 1.0\ncomment rigrecon planar reconstruction: object points (object frame), one colour per camera\n"
      << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  std::size_t k = 0;
  for (const auto& c : est.cameras) {
    const unsigned char* col = kColors[k++ % 8];
    for (Eigen::Index i = 0; i < c.points.cols(); ++i) {
      const Vector3d p = c.points.col(i);
      out << p.x() << " " << p.y() << " " << p.z() << " " << int(col[0]) << " " << int(col[1]) << " " << int(col[2]) << "\n";
    }
  }
  if (!out) throw InputError("error writing '" + ply_path + "'");
}

}  // namespace rigrecon::viz
