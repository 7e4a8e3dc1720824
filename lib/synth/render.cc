#include "synth/render.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "synth/random.h"
#include "synth/tag_family.h"

namespace rigrecon::synth {
namespace {

cv::Matx33d ToCv(const Eigen::Matrix3d& m) {
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = m(r, c);
  }
  return out;
}

// Canvas sample coordinates from image coordinates: image pixel ox covers [ox - 1/2, ox + 1/2], split into s
// samples whose centres are at ox - 1/2 + (i + 1/2) / s, i.e. sample index i = s (x - ox + 1/2) - 1/2.
Eigen::Matrix3d CanvasFromImage(int s, const cv::Point& origin_px) {
  Eigen::Matrix3d H;
  H << s, 0, s * (0.5 - origin_px.x) - 0.5, 0, s, s * (0.5 - origin_px.y) - 0.5, 0, 0, 1;
  return H;
}

}  // namespace

CameraRenderer::CameraRenderer(const Scene& scene, int cam)
    : scene_(scene), camera_(scene.cameras.at(cam)), cam_(cam), s_(scene.options.supersample) {
  if (camera_.distortion.model != camera::DistortionModel::kNone) {
    lens_ = true;
    real_ = camera_;
    camera_ = IdealCamera(real_);
  }
  const TagFamily family(scene.options.family);
  const int W = camera_.width, H = camera_.height, s = s_;
  // Ground plane z = 0, ray-cast once per pixel (its texture is smooth: wavelengths >= 5 cm, many pixels),
  // then replicated to the s x s samples so that ground tags and the box are drawn at the sample rate over it;
  // sky (above the horizon) uniform.
  cv::Mat ground_1x(H, W, CV_8U);
  const Eigen::Matrix3d R_world_camera = camera_.T_camera_world.linear().transpose();
  const Eigen::Vector3d c = camera_.Center();
  const Eigen::Vector4d& K = camera_.K;
  for (int y = 0; y < H; ++y) {
    uint8_t* row = ground_1x.ptr<uint8_t>(y);
    const Eigen::Vector3d d0 = R_world_camera * Eigen::Vector3d(-K[2] / K[0], (y - K[3]) / K[1], 1);
    const Eigen::Vector3d dx = R_world_camera.col(0) / K[0];
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d d = d0 + x * dx;
      double g = 200;
      if (d.z() < -1e-12) {
        const double lambda = -c.z() / d.z();
        g = scene.GroundGrey(c.x() + lambda * d.x(), c.y() + lambda * d.y());
      }
      row[x] = static_cast<uint8_t>(std::lround(g));
    }
  }
  cv::resize(ground_1x, ground_ss_, cv::Size(s * W, s * H), 0, 0, cv::INTER_NEAREST);
  for (const auto& tag : scene.world_tags) {
    Patch patch;
    patch.tag = &tag;
    patch.bits = family.BitImage(tag.id);
    DrawPatch(patch, camera_.T_camera_world * tag.T_parent_tag, cv::Point(0, 0), ground_ss_);
  }
  cv::resize(ground_ss_, ground_, cv::Size(W, H), 0, 0, cv::INTER_AREA);
  for (const auto& tag : scene.object_tags) {
    Patch patch;
    patch.tag = &tag;
    patch.bits = family.BitImage(tag.id);
    object_patches_.push_back(std::move(patch));
  }
  if (lens_) InitLens();
}

const cv::Mat& CameraRenderer::Texture(Patch& patch, int m, double* texel_m, Eigen::Vector2d* origin_m) {
  const SynthTag& tag = *patch.tag;
  const int W = scene_.tag_total_width;
  const double bit = tag.size / scene_.tag_border_width;
  const double ts = bit / m;
  // Texel grid aligned with the bit grid: the tag image spans [-W/2, W/2] bits; margin texels cover the rest
  // of the face.
  const double half = W * bit / 2;
  const int left = std::max(0, static_cast<int>(std::ceil((-tag.face_min.x() - half) / ts - 1e-9)));
  const int right = std::max(0, static_cast<int>(std::ceil((tag.face_max.x() - half) / ts - 1e-9)));
  const int top = std::max(0, static_cast<int>(std::ceil((-tag.face_min.y() - half) / ts - 1e-9)));
  const int bottom = std::max(0, static_cast<int>(std::ceil((tag.face_max.y() - half) / ts - 1e-9)));
  *texel_m = ts;
  *origin_m = Eigen::Vector2d(-half - left * ts, -half - top * ts);  // tag-frame corner of texel (0, 0)
  auto it = patch.textures.find(m);
  if (it != patch.textures.end()) return it->second;
  cv::Mat tex(top + W * m + bottom, left + W * m + right, CV_8U);
  const auto shade = [&](double g) { return cv::saturate_cast<uint8_t>(std::lround(g * tag.shade)); };
  const uint8_t face = shade(tag.face_grey), black = shade(kTagBlack), white = shade(kTagWhite);
  for (int r = 0; r < tex.rows; ++r) {
    uint8_t* row = tex.ptr<uint8_t>(r);
    const int bj = r - top;
    for (int c = 0; c < tex.cols; ++c) {
      const int bi = c - left;
      if (bi < 0 || bj < 0 || bi >= W * m || bj >= W * m) {
        row[c] = face;
      } else {
        row[c] = patch.bits.at<uint8_t>(bj / m, bi / m) > 127 ? white : black;
      }
    }
  }
  return patch.textures.emplace(m, std::move(tex)).first->second;
}

void CameraRenderer::DrawPatch(Patch& patch, const Eigen::Isometry3d& T_camera_tag, const cv::Point& origin_px,
                               cv::Mat& canvas) {
  const SynthTag& tag = *patch.tag;
  const Eigen::Vector4d& K = camera_.K;
  // Face polygon in canvas samples.
  const Eigen::Matrix3d H_canvas_image = CanvasFromImage(s_, origin_px);
  const Eigen::Vector2d rect[4] = {{tag.face_min.x(), tag.face_min.y()}, {tag.face_max.x(), tag.face_min.y()},
                                   {tag.face_max.x(), tag.face_max.y()}, {tag.face_min.x(), tag.face_max.y()}};
  Eigen::Vector2d poly[4];
  for (int v = 0; v < 4; ++v) {
    Eigen::Vector2d uv;
    if (!camera_.Project(T_camera_tag * Eigen::Vector3d(rect[v].x(), rect[v].y(), 0), &uv)) return;  // behind
    poly[v] = (H_canvas_image * uv.homogeneous()).hnormalized();
  }
  double x0 = poly[0].x(), x1 = x0, y0 = poly[0].y(), y1 = y0;
  for (const auto& p : poly) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  const cv::Rect bbox = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1),
                                 cv::Point(static_cast<int>(std::ceil(x1)) + 2, static_cast<int>(std::ceil(y1)) + 2)) &
                        cv::Rect(0, 0, canvas.cols, canvas.rows);
  if (bbox.empty()) return;
  // Texture resolution: at least one texel per canvas sample along the face's most stretched edge.
  double samples_per_m = 0;
  for (int v = 0; v < 4; ++v) {
    samples_per_m = std::max(samples_per_m, (poly[v] - poly[(v + 1) % 4]).norm() / (rect[v] - rect[(v + 1) % 4]).norm());
  }
  const double bit = tag.size / scene_.tag_border_width;
  const int m = std::clamp(static_cast<int>(std::ceil(bit * samples_per_m)), 2, 64);
  double ts = 0;
  Eigen::Vector2d org;
  const cv::Mat& tex = Texture(patch, m, &ts, &org);
  // Texture pixel (a, b) (centres at integers) -> tag plane -> image -> canvas -> patch.
  Eigen::Matrix3d H_tag_texture;
  H_tag_texture << ts, 0, org.x() + 0.5 * ts, 0, ts, org.y() + 0.5 * ts, 0, 0, 1;
  Eigen::Matrix3d H_image_tag;  // K [r1 r2 t]
  H_image_tag.col(0) = T_camera_tag.linear().col(0);
  H_image_tag.col(1) = T_camera_tag.linear().col(1);
  H_image_tag.col(2) = T_camera_tag.translation();
  Eigen::Matrix3d Kmat;
  Kmat << K[0], 0, K[2], 0, K[1], K[3], 0, 0, 1;
  H_image_tag = Kmat * H_image_tag;
  Eigen::Matrix3d H_patch_canvas = Eigen::Matrix3d::Identity();
  H_patch_canvas(0, 2) = -bbox.x;
  H_patch_canvas(1, 2) = -bbox.y;
  const Eigen::Matrix3d H_texture_patch = (H_patch_canvas * H_canvas_image * H_image_tag * H_tag_texture).inverse();
  cv::Mat warped;
  cv::warpPerspective(tex, warped, ToCv(H_texture_patch), bbox.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_REPLICATE);
  cv::Mat mask = cv::Mat::zeros(bbox.size(), CV_8U);
  constexpr int kShift = 8;
  cv::Point pts[4];
  for (int v = 0; v < 4; ++v) {
    pts[v] = cv::Point(static_cast<int>(std::lround((poly[v].x() - bbox.x) * (1 << kShift))),
                       static_cast<int>(std::lround((poly[v].y() - bbox.y) * (1 << kShift))));
  }
  cv::fillConvexPoly(mask, pts, 4, cv::Scalar(255), cv::LINE_8, kShift);
  warped.copyTo(canvas(bbox), mask);
}

cv::Mat CameraRenderer::Render(const Eigen::Isometry3d& T_world_object) {
  if (lens_) return RenderThroughLens(T_world_object);
  cv::Mat image = ground_.clone();
  cv::Rect roi;
  cv::Mat canvas;
  if (!RenderBoxCanvas(T_world_object, &roi, &canvas)) return image;
  cv::Mat small;
  cv::resize(canvas, small, roi.size(), 0, 0, cv::INTER_AREA);
  small.copyTo(image(roi));
  return image;
}

bool CameraRenderer::RenderBoxCanvas(const Eigen::Isometry3d& T_world_object, cv::Rect* roi_out, cv::Mat* canvas_out) {
  const SynthOptions& o = scene_.options;
  const double a = o.box_size / 2, h = o.box_height;
  const Eigen::Isometry3d T_camera_object = camera_.T_camera_world * T_world_object;
  // Image region of the box.
  std::vector<Eigen::Vector2d> verts;
  for (int v = 0; v < 8; ++v) {
    Eigen::Vector2d uv;
    if (!camera_.Project(T_camera_object * Eigen::Vector3d((v & 1) ? a : -a, (v & 2) ? a : -a, (v & 4) ? h : 0), &uv)) {
      return false;  // the box is (partly) behind the camera: not drawn
    }
    verts.push_back(uv);
  }
  double x0 = verts[0].x(), x1 = x0, y0 = verts[0].y(), y1 = y0;
  for (const auto& p : verts) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - 2, static_cast<int>(std::floor(y0)) - 2),
                                cv::Point(static_cast<int>(std::ceil(x1)) + 3, static_cast<int>(std::ceil(y1)) + 3)) &
                       cv::Rect(0, 0, camera_.width, camera_.height);
  if (roi.empty()) return false;
  const int s = s_;
  cv::Mat canvas = ground_ss_(cv::Rect(s * roi.x, s * roi.y, s * roi.width, s * roi.height)).clone();
  // Silhouette first (convex hull of the vertices), so that no background shows through between faces.
  const Eigen::Matrix3d H_canvas_image = CanvasFromImage(s, roi.tl());
  constexpr int kShift = 8;
  std::vector<cv::Point> pts, hull;
  for (const auto& uv : verts) {
    const Eigen::Vector2d p = (H_canvas_image * uv.homogeneous()).hnormalized();
    pts.emplace_back(static_cast<int>(std::lround(p.x() * (1 << kShift))), static_cast<int>(std::lround(p.y() * (1 << kShift))));
  }
  cv::convexHull(pts, hull);
  cv::fillConvexPoly(canvas, hull, cv::Scalar(90), cv::LINE_8, kShift);
  const Eigen::Vector3d center = camera_.Center();
  for (auto& patch : object_patches_) {
    const Eigen::Isometry3d T_world_tag = T_world_object * patch.tag->T_parent_tag;
    const Eigen::Vector3d n = -T_world_tag.linear().col(2);
    if (n.dot(center - T_world_tag.translation()) <= 0) continue;  // back face
    DrawPatch(patch, camera_.T_camera_world * T_world_tag, roi.tl(), canvas);
  }
  *roi_out = roi;
  *canvas_out = canvas;
  return true;
}

void CameraRenderer::Degrade(cv::Mat& image, int frame) const {
  const SynthOptions& o = scene_.options;
  if (o.blur_sigma_px > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), o.blur_sigma_px);
  if (o.image_noise_sigma > 0) {
    cv::RNG rng(SplitMix64(o.seed ^ SplitMix64(0x1000 + static_cast<uint64_t>(cam_) * 1'000'003 + frame)));
    cv::Mat noise(image.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, o.image_noise_sigma);
    cv::Mat f;
    image.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(image, CV_8U);
  }
}

}  // namespace rigrecon::synth
