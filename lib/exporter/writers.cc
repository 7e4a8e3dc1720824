#include "exporter/writers.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <Eigen/Geometry>

#include "camera/calibration_io.h"
#include "common/check.h"
#include "io/json_util.h"

namespace rigrecon::exporter {
namespace fs = std::filesystem;
namespace {

constexpr unsigned char kColors[8][3] = {{230, 25, 75}, {60, 180, 75}, {0, 130, 200}, {245, 130, 48},
                                         {145, 30, 180}, {70, 240, 240}, {240, 50, 230}, {128, 128, 0}};

void RequirePinhole(const ExportScene& s, const std::string& format) {
  if (s.any_affine()) {
    throw InputError(format + " has no affine camera model and this is an affine planar result (" + s.note +
                     "); export it with --format opencv (P_affine per camera) or ply, or solve with intrinsics "
                     "for a perspective result");
  }
}

void RequireImageSize(const ExportScene& s, const std::string& format) {
  for (const auto& c : s.cameras) {
    if (c.model.image_size[0] <= 0) {
      throw InputError(format + " needs each camera's image size and the result has none for " + c.id +
                       ": give --observations OBS.json (the input the result was solved from)");
    }
  }
}

void MakeDir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError("cannot create the folder " + dir + ": " + ec.message());
}

std::string Num(double v) {
  std::ostringstream o;
  o << std::setprecision(17) << v;
  return o.str();
}

std::string OpenCvMatrix(const Eigen::MatrixXd& m) {
  std::ostringstream o;
  o << "!!opencv-matrix\n   rows: " << m.rows() << "\n   cols: " << m.cols() << "\n   dt: d\n   data: [ ";
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) o << (r || c ? ", " : "") << Num(m(r, c));
  }
  o << " ]\n";
  return o.str();
}

std::string Quote(const std::string& s) {
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\\\"") : std::string(1, ch);
  return q + "\"";
}

void Append(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::app);
  out << text;
  if (!out) throw InputError("cannot write " + path);
}

void Prepend(const std::string& path, const std::string& header) {
  const std::string body = io::ReadTextFile(path);
  io::WriteTextFile(path, header + body);
}

std::string CommentLines(const std::string& prefix, const ExportScene& s) {
  return prefix + " rigrecon export of a " + s.source_format + " (" + s.model + "): " + s.note + "\n" + prefix +
         " units: " + s.units + "\n";
}

Eigen::Matrix4d Inverse(const Eigen::Matrix4d& T) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -T.topLeftCorner<3, 3>().transpose() * T.topRightCorner<3, 1>();
  return inv;
}

Eigen::Quaterniond Rotation(const Eigen::Matrix4d& T) { return Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized(); }

}  // namespace

const std::vector<std::string>& ExportFormats() {
  static const std::vector<std::string> formats = {"kalibr", "opencv", "ros", "colmap", "ply"};
  return formats;
}

void WriteKalibr(const ExportScene& s, const std::string& path) {
  RequirePinhole(s, "Kalibr");
  RequireImageSize(s, "Kalibr");
  std::vector<camera::KalibrCamera> cams;
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    camera::KalibrCamera k;
    k.name = "cam" + std::to_string(i);
    k.model = s.cameras[i].model;
    if (i > 0) k.T_cn_cnm1 = s.cameras[i].T_camera_rig * Inverse(s.cameras[i - 1].T_camera_rig);
    k.rostopic = "/" + s.cameras[i].id + "/image_raw";
    cams.push_back(std::move(k));
  }
  camera::WriteKalibrCamchain(cams, path);
  std::string header = CommentLines("#", s) + "# cameras:";
  for (std::size_t i = 0; i < s.cameras.size(); ++i) header += " cam" + std::to_string(i) + "=" + s.cameras[i].id;
  Prepend(path, header + "\n");
}

void WriteOpenCv(const ExportScene& s, const std::string& dir) {
  MakeDir(dir);
  for (const auto& c : s.cameras) {
    const std::string path = (fs::path(dir) / (c.id + ".yaml")).string();
    std::string extra;
    if (c.affine) {
      // No camera_matrix: an affine camera is not a pinhole one; cv::FileStorage reads these nodes as they are.
      io::WriteTextFile(path, "%YAML:1.0\n---\n");
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();  // orientation: rows of P[:, 0:3] / rho and their cross product
      if (c.rho > 0) {
        R.row(0) = c.P_affine.block<1, 3>(0, 0) / c.rho;
        R.row(1) = c.P_affine.block<1, 3>(1, 0) / c.rho;
        R.row(2) = R.row(0).cross(R.row(1));
      }
      extra += "rigrecon_model: affine\nP_affine: " + OpenCvMatrix(c.P_affine) + "rho: " + Num(c.rho) + "\n" +
               "R_camera_rig_approx: " + OpenCvMatrix(R);
      if (c.model.image_size[0] > 0) {
        extra += "image_width: " + std::to_string(c.model.image_size[0]) + "\nimage_height: " +
                 std::to_string(c.model.image_size[1]) + "\n";
      }
    } else {
      camera::WriteOpenCvCalibration(c.model, path);
      extra += "rigrecon_model: " + s.model + "\n";
      extra += "T_camera_rig: " + OpenCvMatrix(c.T_camera_rig);
      extra += "R_camera_rig: " + OpenCvMatrix(c.T_camera_rig.topLeftCorner<3, 3>());
      extra += "t_camera_rig: " + OpenCvMatrix(c.T_camera_rig.topRightCorner<3, 1>());
    }
    extra += "rigrecon_camera_id: " + Quote(c.id) + "\nrigrecon_units: " + Quote(s.units) + "\nrigrecon_note: " + Quote(s.note) + "\n";
    Append(path, extra);
  }
}

void WriteRos(const ExportScene& s, const std::string& dir) {
  RequirePinhole(s, "ROS camera_info");
  RequireImageSize(s, "ROS camera_info");
  MakeDir(dir);
  std::ostringstream tf;
  tf << CommentLines("#", s)
     << "# Static transforms (geometry_msgs/TransformStamped fields): pose of each camera's optical frame in the\n"
     << "# rig frame, p_rig = T_rig_camera p_camera (what `ros2 run tf2_ros static_transform_publisher` takes).\n"
     << "transforms:\n";
  for (const auto& c : s.cameras) {
    camera::WriteRosCameraInfo(c.model, c.id, (fs::path(dir) / (c.id + ".yaml")).string());
    const Eigen::Matrix4d T = Inverse(c.T_camera_rig);
    const Eigen::Quaterniond q = Rotation(T);
    tf << "  - header: {frame_id: rig}\n"
       << "    child_frame_id: " << c.id << "_optical_frame\n"
       << "    transform:\n"
       << "      translation: {x: " << Num(T(0, 3)) << ", y: " << Num(T(1, 3)) << ", z: " << Num(T(2, 3)) << "}\n"
       << "      rotation: {x: " << Num(q.x()) << ", y: " << Num(q.y()) << ", z: " << Num(q.z()) << ", w: " << Num(q.w())
       << "}\n";
  }
  io::WriteTextFile((fs::path(dir) / "tf.yaml").string(), tf.str());
}

void WriteColmap(const ExportScene& s, const std::string& dir) {
  RequirePinhole(s, "COLMAP");
  RequireImageSize(s, "COLMAP");
  MakeDir(dir);
  // COLMAP's image coordinates put the top-left pixel's centre at (0.5, 0.5), as rigrecon: K unchanged.
  std::ostringstream cams;
  cams << CommentLines("#", s) << "# Camera list with one line of data per camera:\n"
       << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n# Number of cameras: " << s.cameras.size() << "\n";
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const auto& m = s.cameras[i].model;
    std::vector<double> params = {m.K[0], m.K[1], m.K[2], m.K[3]};
    std::string name = "PINHOLE";
    const auto& d = m.distortion.coeffs;
    if (m.distortion.model == camera::DistortionModel::kRadTan) {
      if (d.size() == 4 || (d.size() == 5 && d[4] == 0)) {
        name = "OPENCV";
        params.insert(params.end(), d.begin(), d.begin() + 4);
      } else {
        name = "FULL_OPENCV";  // k1 k2 p1 p2 k3 k4 k5 k6
        std::vector<double> full(8, 0.0);
        for (std::size_t k = 0; k < d.size() && k < 8; ++k) full[k] = d[k];
        params.insert(params.end(), full.begin(), full.end());
      }
    } else if (m.distortion.model == camera::DistortionModel::kEquidistant) {
      name = "OPENCV_FISHEYE";
      params.insert(params.end(), d.begin(), d.end());
    }
    cams << i + 1 << " " << name << " " << m.image_size[0] << " " << m.image_size[1];
    for (double p : params) cams << " " << Num(p);
    cams << "\n";
  }
  std::ostringstream imgs;
  imgs << "# Image list with two lines of data per image:\n"
       << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
       << "# Number of images: " << s.views.size() << ", poses world (rig) -> camera\n";
  for (std::size_t i = 0; i < s.views.size(); ++i) {
    const ExportView& v = s.views[i];
    const Eigen::Quaterniond q = Rotation(v.T_camera_rig);
    imgs << i + 1 << " " << Num(q.w()) << " " << Num(q.x()) << " " << Num(q.y()) << " " << Num(q.z()) << " "
         << Num(v.T_camera_rig(0, 3)) << " " << Num(v.T_camera_rig(1, 3)) << " " << Num(v.T_camera_rig(2, 3)) << " "
         << v.camera + 1 << " " << v.name << "\n\n";
  }
  std::ostringstream pts;
  pts << "# 3D point list with one line of data per point:\n"
      << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
      << "# Number of points: " << s.points.size() << " (rig frame" << (s.source_format.find("planar") != std::string::npos ? ", object at its first frame's pose" : "") << ")\n";
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const ExportPoint& p = s.points[i];
    const unsigned char* col = p.camera < 0 ? kColors[0] : kColors[p.camera % 8];
    pts << i + 1 << " " << Num(p.X_rig.x()) << " " << Num(p.X_rig.y()) << " " << Num(p.X_rig.z()) << " " << int(col[0])
        << " " << int(col[1]) << " " << int(col[2]) << " 0\n";
  }
  io::WriteTextFile((fs::path(dir) / "cameras.txt").string(), cams.str());
  io::WriteTextFile((fs::path(dir) / "images.txt").string(), imgs.str());
  io::WriteTextFile((fs::path(dir) / "points3D.txt").string(), pts.str());
}

void WritePly(const ExportScene& s, const std::string& path) {
  const bool planar = s.source_format.find("planar") != std::string::npos;
  std::vector<Eigen::Vector3d> centres;
  if (!planar) {
    for (const auto& c : s.cameras) {
      if (!c.affine) centres.push_back(-c.T_camera_rig.topLeftCorner<3, 3>().transpose() * c.T_camera_rig.topRightCorner<3, 1>());
    }
  }
  std::ostringstream o;
  o << "ply\nformat ascii 1.0\n"
    << "comment rigrecon export of a " << s.source_format << " (" << s.model << ")\n"
    << "comment units: " << s.units << "\n"
    << "comment frame: " << (planar ? "object frame (the moving body's points)" : "reconstruction frame") << "\n"
    << "comment colours: one per camera (the camera that tracks the point);";
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    const unsigned char* col = kColors[i % 8];
    o << " " << s.cameras[i].id << "=" << int(col[0]) << "," << int(col[1]) << "," << int(col[2]);
  }
  o << (centres.empty() ? "" : "; white: camera centres") << "\n"
    << "element vertex " << s.points.size() + centres.size() << "\n"
    << "property float x\nproperty float y\nproperty float z\n"
    << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (const auto& p : s.points) {
    const unsigned char* col = p.camera < 0 ? kColors[0] : kColors[p.camera % 8];
    const Eigen::Vector3d& X = planar ? p.X_object : p.X_rig;
    o << X.x() << " " << X.y() << " " << X.z() << " " << int(col[0]) << " " << int(col[1]) << " " << int(col[2]) << "\n";
  }
  for (const auto& c : centres) o << c.x() << " " << c.y() << " " << c.z() << " 255 255 255\n";
  io::WriteTextFile(path, o.str());
}

void WriteExport(const ExportScene& scene, const std::string& format, const std::string& out) {
  if (format == "kalibr") return WriteKalibr(scene, out);
  if (format == "opencv") return WriteOpenCv(scene, out);
  if (format == "ros") return WriteRos(scene, out);
  if (format == "colmap") return WriteColmap(scene, out);
  if (format == "ply") return WritePly(scene, out);
  throw InputError("--format must be kalibr, opencv, ros, colmap or ply, not '" + format + "'");
}

}  // namespace rigrecon::exporter
