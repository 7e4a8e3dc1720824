// What rigrecon-export writes, read from a result file (docs/formats.md "Exporting"): the cameras (pinhole with
// a pose, or affine as they are), the 3-D points with the camera that saw them, and how far the frame is known.
//   rigrecon.planar_result/1, "model": "affine" (default)  -> affine cameras P (2x4), object points (object frame)
//   rigrecon.planar_result/1, "model": "perspective"       -> K, distortion, T_camera_rig, object points
//   rigrecon.refplane_result/1                             -> one pinhole camera per view from an RQ
//                                                             decomposition of P = K [R | t] (docs/math.md §B),
//                                                             metric only when frame_kind is "metric"
// Points of a planar result are also placed in the rig frame at the first frame's pose (for COLMAP).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"

namespace rigrecon::exporter {

struct ExportCamera {
  std::string id;          // camera id (refplane: "<camera>" for its first view)
  bool affine = false;
  // Pinhole (perspective result, or decomposed from a projective P):
  camera::CameraModel model;                            // K in rigrecon's pixel convention, distortion
  Eigen::Matrix4d T_camera_rig = Eigen::Matrix4d::Identity();  // rig (world) frame -> optical frame
  // Affine (planar closed form): x_px = P[:, 0:3] X_rig + P[:, 3].
  Eigen::Matrix<double, 2, 4> P_affine = Eigen::Matrix<double, 2, 4>::Zero();
  double rho = 0;          // px per rig unit
};

// One image (COLMAP's images.txt): a camera at a time. Static cameras have one view each unless the result
// lists several (refplane: every frame is a view).
struct ExportView {
  int camera = 0;  // index into cameras
  int64_t utime = 0;
  Eigen::Matrix4d T_camera_rig = Eigen::Matrix4d::Identity();
  std::string name;  // "<camera>/<utime>"
};

struct ExportPoint {
  std::string id;           // "<tag>:<k>"
  Eigen::Vector3d X_object = Eigen::Vector3d::Zero();  // object frame (planar) / reconstruction frame (refplane)
  Eigen::Vector3d X_rig = Eigen::Vector3d::Zero();     // rig frame (planar: at the first frame's pose)
  int camera = -1;          // index of the camera that tracks it (colour), -1 = every camera
};

struct ExportScene {
  std::string source_format;  // "rigrecon.planar_result/1" | "rigrecon.refplane_result/1"
  std::string model;          // "affine" | "perspective" | "projective" | "metric"
  std::string units;          // "unscaled (...)" or "m" / the result's units
  std::string note;           // what the numbers are, for a comment line in every file written
  std::vector<ExportCamera> cameras;
  std::vector<ExportView> views;
  std::vector<ExportPoint> points;
  bool all_affine() const;
  bool any_affine() const;
};

// Reads a result; `observations` (optional, "" = none) supplies image sizes (and K for metric refplane views)
// the result does not carry. Throws InputError naming the file and the field.
ExportScene LoadExportScene(const std::string& result_path, const std::string& observations_path = "");

// Scales points (and camera translations, affine rho) so that the median edge of the tags' squares (corner k
// to k+1 of one tag) is `tag_size`; units become "m". Returns the scale factor. Throws InputError without any
// complete tag.
double ScaleToTagSize(ExportScene* scene, double tag_size);

// P (3x4, x ~ P X) = K [R | t] with K upper triangular, positive diagonal, K(2,2) = 1, R a rotation
// (RQ decomposition of P[:, 0:3] with the sign of P chosen so that det > 0). Returns false for a singular P.
bool DecomposeProjection(const Eigen::Matrix<double, 3, 4>& P, Eigen::Matrix3d* K, Eigen::Matrix3d* R,
                         Eigen::Vector3d* t);

}  // namespace rigrecon::exporter
