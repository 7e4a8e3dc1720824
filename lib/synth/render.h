// Renders one camera of a synthetic rig (scene.h; pixel convention and tag frame stated there).
//
// Method: every planar patch (a box face with its tag, a ground tag with its white ring) is drawn through its
// exact plane-to-image homography H = K [r1 r2 t] (T_camera_tag) from a texture whose texel is at most one
// sample wide (the tag's bits are piecewise constant, so texel edges coincide with bit edges), by
// cv::warpPerspective (bilinear) restricted to the patch's bounding box, under a polygon mask; the scene is
// sampled s x s per pixel (SynthOptions::supersample) and box-filtered down (INTER_AREA), which anti-aliases
// every edge. The static part (the textured ground plane, ray-cast per sample, and the ground tags) is
// rendered once per camera; each frame copies it and draws the box over it: the box is convex and rests on
// the ground, so back-face culling plus drawing it last resolves all occlusion.
//
// Lens distortion (render_lens.cc): the scene is drawn as above through an ideal pinhole camera (same pose and
// focal length, no distortion, an image large enough for the lens's whole undistorted field of view), and
// each output sample of the s x s grid takes the ideal render at its undistorted position (inverse mapping:
// unproject the sample through the lens, project with the ideal camera, bilinear lookup in the ideal
// supersampled canvas), then the samples are box-filtered down as before. Pixels outside the region where the
// lens model is invertible are black (vignetted).
#pragma once

#include <map>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "synth/scene.h"

namespace rigrecon::synth {

class CameraRenderer {
 public:
  CameraRenderer(const Scene& scene, int cam);

  // Noise-free, unblurred 8-bit grey image (height x width) with the box in pose T_world_object.
  cv::Mat Render(const Eigen::Isometry3d& T_world_object);
  // Applies the options' blur, then Gaussian pixel noise; deterministic in (seed, camera, frame).
  void Degrade(cv::Mat& image, int frame) const;
  // The static background (ground and ground tags), height x width.
  const cv::Mat& background() const { return lens_ ? lens_ground_ : ground_; }

 private:
  struct Patch {
    const SynthTag* tag = nullptr;
    cv::Mat bits;                      // tag bit image (total_width^2), 0/255
    std::map<int, cv::Mat> textures;   // texels per bit -> texture
  };
  const cv::Mat& Texture(Patch& patch, int texels_per_bit, double* texel_m, Eigen::Vector2d* origin_m);
  // Draws `patch` (tag frame -> camera: T_camera_tag) into a supersampled canvas whose pixel (0, 0) is the
  // first sample of image pixel `origin_px`.
  void DrawPatch(Patch& patch, const Eigen::Isometry3d& T_camera_tag, const cv::Point& origin_px, cv::Mat& canvas);
  // The box over the background, supersampled, in the image region `roi` (px) of camera_; false when the box
  // is not drawn (behind the camera or outside the image).
  bool RenderBoxCanvas(const Eigen::Isometry3d& T_world_object, cv::Rect* roi, cv::Mat* canvas);

  // Lens distortion (render_lens.cc). IdealCamera: the pinhole camera the scene is drawn through;
  // InitLens (after the ideal background): the sample maps and the background through the lens.
  static SynthCamera IdealCamera(const SynthCamera& real);
  void InitLens();
  cv::Mat RenderThroughLens(const Eigen::Isometry3d& T_world_object);

  const Scene& scene_;
  SynthCamera camera_;  // the scene's camera, or its ideal pinhole camera when it has lens distortion
  int cam_;
  int s_;
  cv::Mat ground_ss_;  // supersampled background (s*height x s*width)
  cv::Mat ground_;     // background at image resolution
  std::vector<Patch> object_patches_;
  // Lens distortion only:
  bool lens_ = false;
  SynthCamera real_;         // the scene's camera (with its distortion)
  cv::Mat map_x_, map_y_;    // CV_32F, s*height x s*width: ideal canvas sample of each output sample (< 0: none)
  cv::Mat ideal_px_;         // CV_32FC2, height x width: ideal image position of each output pixel centre
  cv::Mat lens_ground_ss_;   // background through the lens, supersampled
  cv::Mat lens_ground_;      // and at image resolution
};

// Grey levels of the printed tags (not pure 0/255, as printed paper under light).
inline constexpr int kTagBlack = 25;
inline constexpr int kTagWhite = 230;

}  // namespace rigrecon::synth
