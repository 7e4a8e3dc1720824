// Lens distortion in the renderer (render.h): inverse mapping from each output sample through the lens to an
// ideal pinhole render. Pixel coordinates here are the renderer's internal (OpenCV) convention (scene.h).
#include <algorithm>
#include <cmath>

#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "synth/render.h"

namespace rigrecon::synth {
namespace {

// Output pixels whose undistorted ray is further than this from the optical axis stay black: an ideal
// pinhole image of them would be unboundedly large (tan θ), and no rendered scene needs them.
constexpr double kMaxRayAngle = 80.0 * 3.14159265358979323846 / 180.0;
constexpr int kMaxIdealSide = 6000;  // px, ideal image (before supersampling)
constexpr double kIdealOversampling = 2;  // ideal pixels per output pixel (at the least magnified point)

}  // namespace

SynthCamera CameraRenderer::IdealCamera(const SynthCamera& real) {
  const camera::Undistorter lens(real.InternalModel());
  const double r_lim = std::min(std::tan(kMaxRayAngle), lens.max_valid_radius());
  // Undistorted extent of the image (pixel centres and the outer pixel edges) and the lens's largest local
  // magnification (σ_max of d(x_d) / d(x)): the ideal image samples at least as densely as the output.
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0, magnification = 1;
  bool any = false;
  // A grid over the image from edge to edge (pixel centres are integers, edges at -1/2 and w - 1/2).
  const int nu = real.width / 2 + 1, nv = real.height / 2 + 1;
  for (int jv = 0; jv <= nv; ++jv) {
    for (int ju = 0; ju <= nu; ++ju) {
      const Eigen::Vector2d uv(-0.5 + real.width * double(ju) / nu, -0.5 + real.height * double(jv) / nv);
      const camera::UnprojectResult r = lens.Unproject(uv);
      if (!r.ok() || r.xy.norm() > r_lim) continue;
      x0 = any ? std::min(x0, r.xy.x()) : r.xy.x();
      x1 = any ? std::max(x1, r.xy.x()) : r.xy.x();
      y0 = any ? std::min(y0, r.xy.y()) : r.xy.y();
      y1 = any ? std::max(y1, r.xy.y()) : r.xy.y();
      any = true;
      Eigen::Matrix2d J;
      lens.model().Distort(r.xy, &J);
      magnification = std::max(magnification, Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues()[0]);
    }
  }
  RIGRECON_CHECK(any) << real.id << ": no pixel of the image can be unprojected through the lens";
  // Twice as dense as the output where the lens magnifies least: the bilinear lookups of the inverse mapping
  // then blur by at most a quarter of an output sample.
  const double scale = kIdealOversampling * std::min(magnification, 2.0);
  SynthCamera ideal = real;
  ideal.distortion = {};
  ideal.max_valid_radius = std::numeric_limits<double>::infinity();
  const double fx = real.K[0] * scale, fy = real.K[1] * scale;
  const int margin = 3;  // px beyond the extent, so that bilinear lookups near the edge stay inside
  ideal.width = static_cast<int>(std::ceil((x1 - x0) * fx)) + 2 * margin;
  ideal.height = static_cast<int>(std::ceil((y1 - y0) * fy)) + 2 * margin;
  RIGRECON_CHECK(ideal.width <= kMaxIdealSide && ideal.height <= kMaxIdealSide)
      << real.id << ": the lens's undistorted field of view needs an ideal image of " << ideal.width << "x"
      << ideal.height << " px";
  // Principal point on the output's sample grid (an integer number of ideal pixels from the output's, scaled),
  // so that a lens without distortion maps samples onto samples.
  ideal.K = Eigen::Vector4d(fx, fy, std::ceil(margin - x0 * fx - scale * real.K[2]) + scale * real.K[2],
                            std::ceil(margin - y0 * fy - scale * real.K[3]) + scale * real.K[3]);
  ideal.width += 1;
  ideal.height += 1;
  return ideal;
}

void CameraRenderer::InitLens() {
  const int s = s_, W = real_.width, H = real_.height;
  const camera::Undistorter lens(real_.InternalModel());
  const double r_lim = std::min(std::tan(kMaxRayAngle), lens.max_valid_radius());
  const Eigen::Vector4d& Ki = camera_.K;
  map_x_.create(s * H, s * W, CV_32F);
  map_y_.create(s * H, s * W, CV_32F);
  ideal_px_.create(H, W, CV_32FC2);
  // Each output pixel is unprojected exactly; its s x s samples (offsets up to half a pixel) follow from the
  // local Jacobian d(xy) / d(uv), whose second-order error over half a pixel is far below a sample.
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      Eigen::Matrix2d J;
      const camera::UnprojectResult r = lens.Unproject(Eigen::Vector2d(u, v), &J);
      const bool ok = r.ok() && r.xy.norm() <= r_lim;
      const Eigen::Vector2d ideal = ok ? Eigen::Vector2d(Ki[0] * r.xy.x() + Ki[2], Ki[1] * r.xy.y() + Ki[3])
                                       : Eigen::Vector2d(-1e6, -1e6);
      ideal_px_.at<cv::Vec2f>(v, u) = cv::Vec2f(static_cast<float>(ideal.x()), static_cast<float>(ideal.y()));
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          float mx = -1e6f, my = -1e6f;
          if (ok) {
            // Sample (i, j) of pixel (u, v) sits at (u - 1/2 + (i + 1/2) / s, ...); ideal canvas sample index
            // = s (x_ideal + 1/2) - 1/2 (render.cc CanvasFromImage with origin 0).
            const Eigen::Vector2d d((i + 0.5) / s - 0.5, (j + 0.5) / s - 0.5);
            const Eigen::Vector2d xy = r.xy + J * d;
            const double xi = Ki[0] * xy.x() + Ki[2], yi = Ki[1] * xy.y() + Ki[3];
            mx = static_cast<float>(s * (xi + 0.5) - 0.5);
            my = static_cast<float>(s * (yi + 0.5) - 0.5);
          }
          map_x_.at<float>(s * v + j, s * u + i) = mx;
          map_y_.at<float>(s * v + j, s * u + i) = my;
        }
      }
    }
  }
  cv::remap(ground_ss_, lens_ground_ss_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::resize(lens_ground_ss_, lens_ground_, cv::Size(W, H), 0, 0, cv::INTER_AREA);
}

cv::Mat CameraRenderer::RenderThroughLens(const Eigen::Isometry3d& T_world_object) {
  cv::Mat image = lens_ground_.clone();
  cv::Rect roi_i;
  cv::Mat canvas_i;
  if (!RenderBoxCanvas(T_world_object, &roi_i, &canvas_i)) return image;
  // Output pixels whose ideal position falls in the box's ideal region (one pixel of margin for the samples).
  const float ax = roi_i.x - 1.0f, ay = roi_i.y - 1.0f;
  const float bx = roi_i.x + roi_i.width + 1.0f, by = roi_i.y + roi_i.height + 1.0f;
  int u0 = real_.width, u1 = -1, v0 = real_.height, v1 = -1;
  for (int v = 0; v < real_.height; ++v) {
    const cv::Vec2f* row = ideal_px_.ptr<cv::Vec2f>(v);
    for (int u = 0; u < real_.width; ++u) {
      if (row[u][0] >= ax && row[u][0] <= bx && row[u][1] >= ay && row[u][1] <= by) {
        u0 = std::min(u0, u);
        u1 = std::max(u1, u);
        v0 = std::min(v0, v);
        v1 = std::max(v1, v);
      }
    }
  }
  if (u1 < 0) return image;
  const cv::Rect roi = cv::Rect(cv::Point(u0 - 1, v0 - 1), cv::Point(u1 + 2, v1 + 2)) &
                       cv::Rect(0, 0, real_.width, real_.height);
  const int s = s_;
  const cv::Rect roi_ss(s * roi.x, s * roi.y, s * roi.width, s * roi.height);
  cv::Mat mx = map_x_(roi_ss) - static_cast<float>(s * roi_i.x);
  cv::Mat my = map_y_(roi_ss) - static_cast<float>(s * roi_i.y);
  // Samples that look up outside the box's ideal canvas keep the background through the lens.
  cv::Mat samples = lens_ground_ss_(roi_ss).clone();
  cv::remap(canvas_i, samples, mx, my, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  cv::Mat small;
  cv::resize(samples, small, roi.size(), 0, 0, cv::INTER_AREA);
  small.copyTo(image(roi));
  return image;
}

}  // namespace rigrecon::synth
