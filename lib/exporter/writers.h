// rigrecon-export's formats (docs/formats.md "Exporting"). Pixel conventions are converted where the format's
// differs (OpenCV, ROS and Kalibr files: through lib/camera's writers; COLMAP shares rigrecon's). Every file
// starts with (or carries) a note saying what the numbers are. Formats that cannot hold affine cameras refuse
// affine results with InputError saying so (OpenCV's YAML and PLY carry them as they are).
#pragma once

#include <string>
#include <vector>

#include "exporter/export_scene.h"

namespace rigrecon::exporter {

// The --format names, in the order of the help text.
const std::vector<std::string>& ExportFormats();

// Kalibr camchain (one file): camN with intrinsics, distortion, resolution, T_cn_cnm1 (camN <- cam(N-1)).
void WriteKalibr(const ExportScene& scene, const std::string& path);
// OpenCV (a folder): <camera>.yaml per camera, cv::FileStorage-readable: camera_matrix, distortion_coefficients,
// image_width/height (lib/camera's writer) + T_camera_rig, R_camera_rig, t_camera_rig; affine: P_affine, rho.
void WriteOpenCv(const ExportScene& scene, const std::string& dir);
// ROS (a folder): <camera>.yaml camera_info per camera + tf.yaml, the static transforms rig -> camera as
// geometry_msgs/TransformStamped fields (translation, rotation quaternion x y z w).
void WriteRos(const ExportScene& scene, const std::string& dir);
// COLMAP text model (a folder): cameras.txt, images.txt (world-to-camera poses), points3D.txt.
void WriteColmap(const ExportScene& scene, const std::string& dir);
// PLY (one file): the points, one colour per camera, a units comment; pinhole cameras' centres as white vertices.
void WritePly(const ExportScene& scene, const std::string& path);

// Dispatch by format name; throws InputError for an unknown one.
void WriteExport(const ExportScene& scene, const std::string& format, const std::string& out);

}  // namespace rigrecon::exporter
