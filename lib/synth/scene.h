// Synthetic rig scene: K static perspective cameras, a textured ground plane, static tags lying on the ground
// and a box covered in AprilTags that moves on the ground plane. Everything is a deterministic function of
// `SynthOptions` (the seed included); the renderer (render.h) and the writer (rig_writer.h) only read a Scene.
//
// Conventions (the project's, see docs/formats.md; pinned by render_accuracy_test.cc):
// * Pixels (rigrecon's convention, docs/formats.md): libapriltag's. The top-left pixel covers [0, 1) x [0, 1)
//   and its centre is (0.5, 0.5), x right, y down. libapriltag 3.3.0 reports corners and centres that way
//   (refine_edges reads pixel floor(x), its bilinear lookup uses floor(x - 0.5)): measured on these renders,
//   its corners are the projections in this convention to 0.07 px (median). Every rigrecon file the renderer
//   writes (groundtruth.json K and P_affine, observations.json) uses it, so detections on the bus compare
//   directly with them.
//   Internally the scene and the renderer use OpenCV's convention (centre of the top-left pixel at (0, 0)):
//   SynthCamera::K and Project() are in it, and so is the OpenCV calibration file <cam>.yaml. The two differ
//   by kApriltagPixelOffset on both axes (render_accuracy_test.cc pins it).
// * World (rig) frame: z up, ground plane z = 0. Camera frame: optical (x right, y down, z forward).
//   `T_a_b` maps points in frame b to frame a (p_a = T_a_b p_b).
// * Object frame: the box's own frame; the box occupies [-a, a] x [-a, a] x [0, h] (a = box_size / 2,
//   h = box_height), so the object frame origin lies on the ground in the middle of the box's footprint.
//   Motion (docs/math.md §A.0 with axis a = e3, V = [e1 e2]): T_world_object = [Rz(angle), (t1, t2, 0); 0 1].
// * Tag frame (the frame libapriltag's pose estimator uses): origin at the tag centre, x to the right of the
//   printed tag image, y down the printed image, z into the tag (away from a viewer who reads it). The tag's
//   visible face therefore has outward normal -z. With half size s = tag_size / 2 (tag_size = edge of the
//   black border square, libapriltag's "tag size"), corner k in the tag frame is
//       k = 0: (-s, +s, 0)   bottom-left of the printed image
//       k = 1: (+s, +s, 0)   bottom-right
//       k = 2: (+s, -s, 0)   top-right
//       k = 3: (-s, -s, 0)   top-left
//   and the centre "c" is (0, 0, 0). Seen upright in an image (tag x -> image right, tag y -> image down) this
//   is libapriltag's order p[0] bottom-left, p[1] bottom-right, p[2] top-right, p[3] top-left, so ground-truth
//   corner k is the corner that libapriltag reports as p[k], and "c" projects to its detection centre (the
//   intersection of the diagonals).
// * Tag image: apriltag_to_image(family, id) gives total_width x total_width bits (tag36h11: 10 x 10, the
//   outer ring white); the detected border square is width_at_border bits (tag36h11: 8), so one bit is
//   tag_size / width_at_border metres and bit column i spans tag-frame x in [(i - W/2) b, (i + 1 - W/2) b],
//   W = total_width, b = bit size.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "camera/camera_model.h"

namespace rigrecon::synth {

// rigrecon/libapriltag pixel coordinates minus the renderer's internal OpenCV coordinates, both axes.
inline constexpr double kApriltagPixelOffset = 0.5;

// Trajectory of the box on the ground. Only kLissajous spans the 5-D planar-motion subspace robustly
// (docs/math.md §A.10); the others are the degenerate inputs of docs/math.md §C.5, for solver tests.
enum class MotionType {
  kLissajous,    // t on a Lissajous-like curve, angle sweeping widely back and forth (independent periods)
  kCircle,       // driving on a circle, heading tangent to it: rank W = 3
  kTurntable,    // rotation about a fixed centre: rank 3
  kTranslation,  // pure translation on the Lissajous curve, fixed angle: rank 3
  kLine,         // angle sweeps, translation along a straight line: rank 4
};
MotionType ParseMotionType(const std::string& name);  // throws InputError
std::string MotionTypeName(MotionType type);

struct SynthOptions {
  // --- randomness and timing
  uint64_t seed = 1;             // everything random (camera jitter, phases, texture, noise, drops) follows it
  int width = 640;               // px
  int height = 480;              // px
  double fps = 30;               // frames per second of every camera
  double duration_s = 20;        // s; frames per camera = round(duration * fps)
  int64_t start_utime = 1'700'000'000'000'000;  // µs, world clock of the first exposure
  double exposure_phase_jitter = 0;  // fraction of a frame period: camera k exposes at phase_k in
                                     // [0, jitter / fps) (unsynchronised cameras); 0 = simultaneous exposures
  // --- image formation
  int supersample = 3;           // s x s samples per pixel (box filter), >= 1
  double blur_sigma_px = 0;      // Gaussian optical blur (px), 0 = none
  double image_noise_sigma = 0;  // Gaussian pixel noise (grey levels of 255), 0 = none
  double observation_noise_px = 0;  // Gaussian noise on observations.json points (px per axis), 0 = exact
  double drop_probability = 0;   // each camera frame is independently dropped (no image, timestamp, observation)
  std::vector<int64_t> clock_offsets_us;  // per camera (camera clock minus world clock); empty = random below
  int64_t random_clock_offset_us = 0;     // without explicit offsets: each uniform in [-x, x] µs (0 = none)
  // --- cameras
  int num_cameras = 4;
  double camera_distance = 20;   // m from the scene centre to each camera centre (jittered by +-5 %)
  double elevation_min_deg = 25;  // camera elevation above the ground plane, looking down at the scene
  double elevation_max_deg = 50;
  double roll_max_deg = 3;       // random roll about the optical axis
  double focal_px = 0;           // px, fx = fy; 0 = chosen per camera so that the scene fills `fill` of the image
  double fill = 0.9;             // fraction of the half image the scene's bounding volume may span (auto focal)
  // Per-camera lenses (each empty = the settings above for every camera; else one entry per camera):
  std::vector<double> camera_distances;  // m, exact (no jitter)
  std::vector<double> hfov_deg;          // horizontal field of view through the lens: the ray imaged at the
                                         // middle of the left/right image edge is hfov/2 off the optical axis
  std::vector<camera::Distortion> distortions;  // lens distortion (camera/distortion.h), none = ideal pinhole
  // --- scene
  std::string family = "tag36h11";
  double box_size = 0.3;         // m, edge of the box's square footprint
  double box_height = 0.3;       // m
  double object_tag_size = 0.2;  // m, border square of the box's tags (one per side and one on top)
  int first_object_tag_id = 0;   // sides get ids first..first+3 (object +x, +y, -x, -y), top first+4
  bool reference_tag = true;     // a tag lying flat on the ground whose 4 corners are the reference plane
  int reference_tag_id = 20;
  int num_world_tags = 3;        // further static tags on the ground
  int first_world_tag_id = 10;
  double world_tag_size = 0.2;   // m (reference and world tags)
  double world_tag_radius = 0;   // m from the scene centre; 0 = just outside the trajectory
  // --- motion
  MotionType motion = MotionType::kLissajous;
  double amplitude_x = 0.5;      // m, translation amplitude along world x
  double amplitude_y = 0.35;     // m, along world y
  double angle_amplitude = 1.3;  // rad, amplitude of the angle sweep
  double motion_period_s = 4;    // s, base period (the other components have incommensurate fractions of it);
                                 // short enough that every 2 s window spans the 5-D subspace well (MATH C.1)
  // --- output
  std::string video = "none";    // none | avi (MJPG, lossy) | mkv (FFV1, lossless)
  int png_compression = 1;       // 0-9, PNG is lossless at every level; 1 is fastest
  int threads = 2;               // rendering threads (cameras are rendered in parallel)
  bool progress = true;          // log a progress line every few seconds

  int NumFrames() const;
  void Check() const;  // throws InputError naming the bad option
};

// Presets: "default" (the demo rig: 4 cameras at 20 m, 640x480, 30 fps, 20 s), "small" (quick, for tests:
// 4 cameras, 640x480, 10 fps, 4 s), "wide" (perspective case: cameras at 2.5 m with wide lenses), "table" (a
// real rig: 4 cameras 1.2-2.5 m from a tagged box moving on a table, 70-100° lenses with barrel distortion,
// radtan k1 ≈ -0.3 and one equidistant fisheye, 640x480 at 30 fps).
SynthOptions PresetOptions(const std::string& name);  // throws InputError for an unknown name
std::vector<std::string> PresetNames();

struct SynthCamera {
  std::string id;                 // "cam0", ...
  int width = 0, height = 0;      // px
  Eigen::Vector4d K;              // fx, fy, cx, cy (px)
  Eigen::Isometry3d T_camera_world;
  int64_t clock_offset_us = 0;    // camera clock minus world clock
  int64_t phase_us = 0;           // exposure k at start_utime + phase + round(k * 1e6 / fps), world clock
  // Lens distortion of normalised coordinates before K; set with SetDistortion (which caches the valid radius).
  camera::Distortion distortion;
  double max_valid_radius = std::numeric_limits<double>::infinity();  // camera::CameraModel::MaxValidRadius

  void SetDistortion(const camera::Distortion& d);
  // The camera model in the renderer's internal (OpenCV) pixel convention / in rigrecon's (files, JSON).
  camera::CameraModel InternalModel() const;
  camera::CameraModel FileModel() const;

  Eigen::Vector3d Center() const;  // in the world frame
  // Pixel of a point in the camera frame (through the lens distortion); false when it is not in front of the
  // camera (z <= 1e-9) or outside the region where the lens model is invertible (camera_model.h).
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* uv) const;
  bool ProjectWorld(const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) const;
  bool InImage(const Eigen::Vector2d& uv, double margin_px = 0) const;  // within [m, w-1-m] x [m, h-1-m]
};

// One tag, on the box (parent = object frame) or on the ground (parent = world frame).
struct SynthTag {
  int id = 0;
  double size = 0;           // m, border square edge
  bool on_object = false;
  Eigen::Isometry3d T_parent_tag;
  // Face drawn around the tag (the box face, or the tag's white ring for ground tags), tag frame:
  // x in [face_min.x, face_max.x], y in [face_min.y, face_max.y], z = 0.
  Eigen::Vector2d face_min, face_max;
  uint8_t face_grey = 110;   // grey of the face outside the tag's own bits
  double shade = 1.0;        // brightness factor of the whole face (simple fixed shading per box face)

  // Point "k" (0..3) or centre (k = 4 -> "c") in the tag frame, corner order of the header comment.
  Eigen::Vector3d PointInTag(int k) const;
  Eigen::Vector3d FaceNormalInParent() const;  // outward normal of the visible face (= -z of the tag)
};

std::string PointId(int tag_id, int k);  // "<tag>:<k>", k = 4 -> "<tag>:c"

struct ObjectPose {
  int64_t utime = 0;    // µs, world clock
  double angle = 0;     // rad about world z
  Eigen::Vector2d t = Eigen::Vector2d::Zero();  // m, along world x, y
  Eigen::Isometry3d T_world_object() const;
};

struct Scene {
  SynthOptions options;
  std::vector<SynthCamera> cameras;
  std::vector<SynthTag> object_tags;  // 4 sides then top
  std::vector<SynthTag> world_tags;   // reference tag first (when present), then the static world tags
  int tag_total_width = 10;           // bits across a tag image (family's total_width)
  int tag_border_width = 8;           // bits across the border square (family's width_at_border)
  double ground_wave[8][4] = {};      // ground texture: per component (kx, ky, phase, amplitude)
  double motion_phase[5] = {};        // rad, random phases of the trajectory's components
  double line_direction = 0;          // rad, direction of the kLine trajectory

  // True pose of the box at world time `utime` (µs).
  ObjectPose PoseAt(int64_t utime) const;
  // World-clock exposure time of frame `frame` of camera `cam`.
  int64_t ExposureUtime(int cam, int frame) const;
  double GroundGrey(double x, double y) const;  // ground texture value (0..255) at world (x, y)
  // True when the segment from the camera centre to p_world is blocked by the box in pose T_world_object
  // (used for ground points; the box's own points are handled by back-face culling).
  bool OccludedByBox(const Eigen::Vector3d& camera_center, const Eigen::Vector3d& p_world,
                     const Eigen::Isometry3d& T_world_object) const;
};

// Builds the scene: cameras around the scene centre at the configured distance, azimuths evenly spread and
// jittered, elevations in [min, max], looking at the middle of the box's range; focal lengths (when auto)
// so that the bounding volume of the trajectory and the world tags fills the image. Calls options.Check().
Scene BuildScene(const SynthOptions& options);

// Image points of every visible tag point of one camera for the object pose: a point is visible when its
// tag's face points towards the camera, it is in front of the camera and inside the image ([0, w-1] x
// [0, h-1]), and (ground tags) the box does not block the line of sight. Exact projections, no noise.
std::map<std::string, Eigen::Vector2d> VisiblePoints(const Scene& scene, int cam, const Eigen::Isometry3d& T_world_object);

// Tags a detector must find in a noise-free render: face towards the camera, whole tag (incl. its white ring
// plus `margin_px`) inside the image, every edge of the border square and its width across each pair of
// opposite edges at least `min_edge_px`, and (ground tags) no part of the tag occluded by the box.
std::vector<int> DetectableTags(const Scene& scene, int cam, const Eigen::Isometry3d& T_world_object,
                                double min_edge_px = 25, double margin_px = 2);

// Best affine camera (2x4, px <- world) in the least-squares sense over the scene's points (every object
// point at every frame and every world point); `rms_px` (optional) receives the fit's RMS residual.
Eigen::Matrix<double, 2, 4> AffineApproximation(const Scene& scene, int cam, double* rms_px = nullptr);

}  // namespace rigrecon::synth
