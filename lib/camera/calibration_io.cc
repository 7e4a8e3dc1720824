#include "camera/calibration_io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/LU>
#include <yaml-cpp/yaml.h>

#include "common/check.h"

namespace rigrecon::camera {
namespace {

// One file being read: every error names it and the field.
class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {
    std::ifstream in(path);
    if (!in) Fail("", "cannot open the file");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    // OpenCV writes a YAML 1.0 directive in its own spelling ("%YAML:1.0"), which yaml-cpp rejects: drop it
    // (the `!!opencv-matrix` tags are ordinary YAML and stay).
    if (text.rfind("%YAML", 0) == 0) {
      const size_t eol = text.find('\n');
      text = eol == std::string::npos ? "" : text.substr(eol + 1);
    }
    try {
      root_ = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      Fail("", std::string("invalid YAML: ") + e.what());
    }
    if (!root_.IsMap()) Fail("", "the top level is not a mapping");
  }

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(path_ + ": " + (field.empty() ? "" : field + ": ") + problem);
  }

  const YAML::Node& root() const { return root_; }
  const std::string& path() const { return path_; }

  static bool Has(const YAML::Node& map, const std::string& key) { return map.IsMap() && map[key].IsDefined(); }

  YAML::Node Required(const YAML::Node& map, const std::string& key, const std::string& field) const {
    if (!Has(map, key)) Fail(field, "missing");
    return map[key];
  }

  double Double(const YAML::Node& n, const std::string& field) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) Fail(field, "not a number");
    if (!std::isfinite(v)) Fail(field, "not finite");
    return v;
  }

  int Int(const YAML::Node& n, const std::string& field) const {
    const double v = Double(n, field);
    if (v != std::floor(v) || std::abs(v) > 1e9) Fail(field, "not an integer");
    return static_cast<int>(v);
  }

  std::string String(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(field, "not a string");
    return n.Scalar();
  }

  std::vector<double> List(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) Fail(field, "not a list of numbers");
    std::vector<double> v;
    for (size_t i = 0; i < n.size(); ++i) v.push_back(Double(n[i], field + "[" + std::to_string(i) + "]"));
    return v;
  }

  // An OpenCV / ROS matrix {rows, cols, [dt], data} or a plain list; `rows`×`cols` expected unless -1.
  std::vector<double> Matrix(const YAML::Node& n, const std::string& field, int rows, int cols) const {
    std::vector<double> data;
    if (n.IsMap()) {
      // Bounded before they are multiplied (fuzz_calibration found rows × cols overflowing int): no calibration
      // matrix or coefficient vector has more than 64 rows or columns.
      const int r = Int(Required(n, "rows", field), field + ".rows");
      const int c = Int(Required(n, "cols", field), field + ".cols");
      if (r < 1 || r > 64) Fail(field + ".rows", std::to_string(r) + " is not in 1..64");
      if (c < 1 || c > 64) Fail(field + ".cols", std::to_string(c) + " is not in 1..64");
      if (Has(n, "dt")) {
        const std::string dt = String(n["dt"], field + ".dt");
        if (dt != "d" && dt != "f") Fail(field + ".dt", "'" + dt + "' is not a floating-point type (d or f)");
      }
      data = List(Required(n, "data", field), field + ".data");
      if (static_cast<int>(data.size()) != r * c) {
        Fail(field + ".data", std::to_string(data.size()) + " values for " + std::to_string(r) + "×" +
                                  std::to_string(c));
      }
      if ((rows >= 0 && r != rows) || (cols >= 0 && c != cols)) {
        // Coefficient vectors may be a row or a column.
        if (!(rows == 1 && c == 1) && !(cols == 1 && r == 1)) {
          Fail(field, std::to_string(r) + "×" + std::to_string(c) + " where " + std::to_string(rows) + "×" +
                          std::to_string(cols) + " is expected");
        }
      }
    } else {
      data = List(n, field);
      if (rows >= 0 && cols >= 0 && static_cast<int>(data.size()) != rows * cols) {
        Fail(field, std::to_string(data.size()) + " values where " + std::to_string(rows * cols) + " are expected");
      }
    }
    return data;
  }

  // K from a row-major 3×3 pinhole matrix in the file's convention; no skew.
  std::array<double, 4> PinholeMatrix(const std::vector<double>& m, const std::string& field) const {
    if (m[1] != 0 || m[3] != 0 || m[6] != 0 || m[7] != 0 || m[8] != 1) {
      Fail(field, "not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1] (skew is not supported)");
    }
    return {m[0], m[4], m[2] + kFilePixelOffset, m[5] + kFilePixelOffset};
  }

  // Model + coefficients → Distortion; all-zero coefficients mean none.
  Distortion MakeDistortion(DistortionModel model, std::vector<double> coeffs, const std::string& field) const {
    if (model == DistortionModel::kRadTan && (coeffs.size() == 12 || coeffs.size() == 14)) {
      for (size_t i = 8; i < coeffs.size(); ++i) {
        if (coeffs[i] != 0) {
          Fail(field, "thin-prism / tilt coefficients (entries 9..14) are not supported; they must be 0");
        }
      }
      coeffs.resize(8);
    }
    bool all_zero = true;
    for (double c : coeffs) all_zero = all_zero && c == 0;
    if (all_zero) return {};
    if (!IsValidCoeffCount(model, static_cast<int>(coeffs.size()))) {
      Fail(field, std::string(DistortionModelName(model)) + " takes " +
                      (model == DistortionModel::kRadTan ? "4, 5, 8, 12 or 14" : "4") + " coefficients, not " +
                      std::to_string(coeffs.size()));
    }
    return {model, coeffs};
  }

  void CheckModel(const CameraModel& model, const std::string& field) const {
    const std::string problem = model.Validate();
    if (!problem.empty()) Fail(field, problem);
  }

 private:
  std::string path_;
  YAML::Node root_;
};

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string NumList(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Num(v[i]);
  return s + "]";
}

// Row-major pinhole matrix in the files' pixel convention.
std::vector<double> FileMatrix(const CameraModel& m) {
  return {m.K[0], 0, m.K[2] - kFilePixelOffset, 0, m.K[1], m.K[3] - kFilePixelOffset, 0, 0, 1};
}

void WriteText(const std::string& text, const std::string& path) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw InputError(path + ": cannot write the file");
}

void CheckWritable(const CameraModel& model, const std::string& path) {
  const std::string problem = model.Validate();
  RIGRECON_CHECK(problem.empty()) << "writing an invalid camera model to " << path << ": " << problem;
}

DistortionModel ModelFromOpenCvName(const Reader& r, const std::string& name, const std::string& field) {
  if (name == "radtan" || name == "plumb_bob" || name == "rational_polynomial") return DistortionModel::kRadTan;
  if (name == "equidistant" || name == "fisheye" || name == "equi") return DistortionModel::kEquidistant;
  if (name == "none") return DistortionModel::kNone;
  r.Fail(field, "unknown distortion model '" + name +
                    "' (known: radtan, plumb_bob, rational_polynomial, equidistant, fisheye, none)");
}

}  // namespace

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kOpenCv: return "opencv";
    case CalibrationFormat::kRosCameraInfo: return "ros";
    case CalibrationFormat::kKalibrCamchain: return "kalibr";
  }
  return "?";
}

bool ParseCalibrationFormat(const std::string& name, CalibrationFormat* format) {
  for (auto f : {CalibrationFormat::kOpenCv, CalibrationFormat::kRosCameraInfo, CalibrationFormat::kKalibrCamchain}) {
    if (name == CalibrationFormatName(f)) {
      *format = f;
      return true;
    }
  }
  return false;
}

// ---- OpenCV ----

CameraModel ReadOpenCvCalibration(const std::string& path) {
  const Reader r(path);
  const YAML::Node& root = r.root();
  CameraModel model;
  model.K = r.PinholeMatrix(r.Matrix(r.Required(root, "camera_matrix", "camera_matrix"), "camera_matrix", 3, 3),
                            "camera_matrix");
  std::vector<double> coeffs;
  if (Reader::Has(root, "distortion_coefficients")) {
    coeffs = r.Matrix(root["distortion_coefficients"], "distortion_coefficients", 1, -1);
  }
  DistortionModel dm = DistortionModel::kRadTan;
  if (Reader::Has(root, "distortion_model")) {
    dm = ModelFromOpenCvName(r, r.String(root["distortion_model"], "distortion_model"), "distortion_model");
    if (dm == DistortionModel::kNone) {
      for (double c : coeffs) {
        if (c != 0) r.Fail("distortion_coefficients", "non-zero although distortion_model is none");
      }
    }
  }
  if (dm != DistortionModel::kNone) model.distortion = r.MakeDistortion(dm, coeffs, "distortion_coefficients");
  const bool w = Reader::Has(root, "image_width"), h = Reader::Has(root, "image_height");
  if (w != h) r.Fail(w ? "image_height" : "image_width", "missing (image_width and image_height go together)");
  if (w) {
    model.image_size = {r.Int(root["image_width"], "image_width"), r.Int(root["image_height"], "image_height")};
    if (model.image_size[0] <= 0 || model.image_size[1] <= 0) r.Fail("image_width", "image size must be positive");
  }
  r.CheckModel(model, "camera_matrix/distortion_coefficients");
  return model;
}

void WriteOpenCvCalibration(const CameraModel& model, const std::string& path) {
  CheckWritable(model, path);
  std::vector<double> coeffs = model.distortion.coeffs;
  if (!model.HasDistortion()) coeffs.assign(5, 0.0);
  std::ostringstream o;
  o << "%YAML:1.0\n---\n";
  if (model.image_size[0] > 0) {
    o << "image_width: " << model.image_size[0] << "\nimage_height: " << model.image_size[1] << "\n";
  }
  o << "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: " << NumList(FileMatrix(model))
    << "\n";
  // OpenCV itself has no name for its model; rigrecon writes one (cv::FileStorage ignores unknown keys).
  o << "distortion_model: " << DistortionModelName(model.distortion.model) << "\n";
  o << "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: " << coeffs.size() << "\n   dt: d\n   data: "
    << NumList(coeffs) << "\n";
  WriteText(o.str(), path);
}

// ---- ROS camera_info ----

RosCameraInfo ReadRosCameraInfo(const std::string& path) {
  const Reader r(path);
  const YAML::Node& root = r.root();
  // Message dump (width, height, D, K, ...) or camera_calibration_parsers' file (image_width, camera_matrix, ...).
  const bool message = Reader::Has(root, "K");
  const std::string k_field = message ? "K" : "camera_matrix";
  const std::string d_field = message ? "D" : "distortion_coefficients";
  const std::string w_field = message ? "width" : "image_width";
  const std::string h_field = message ? "height" : "image_height";
  RosCameraInfo info;
  CameraModel& model = info.model;
  model.K = r.PinholeMatrix(r.Matrix(r.Required(root, k_field, k_field), k_field, 3, 3), k_field);
  std::vector<double> coeffs;
  if (Reader::Has(root, d_field)) coeffs = r.Matrix(root[d_field], d_field, 1, -1);
  std::string name = "plumb_bob";
  if (Reader::Has(root, "distortion_model")) name = r.String(root["distortion_model"], "distortion_model");
  if (name == "plumb_bob") {
    if (!coeffs.empty() && coeffs.size() != 4 && coeffs.size() != 5) {
      r.Fail(d_field, "plumb_bob takes 5 coefficients, not " + std::to_string(coeffs.size()));
    }
    model.distortion = r.MakeDistortion(DistortionModel::kRadTan, coeffs, d_field);
  } else if (name == "rational_polynomial") {
    if (!coeffs.empty() && coeffs.size() != 8) {
      r.Fail(d_field, "rational_polynomial takes 8 coefficients, not " + std::to_string(coeffs.size()));
    }
    model.distortion = r.MakeDistortion(DistortionModel::kRadTan, coeffs, d_field);
  } else if (name == "equidistant") {
    if (!coeffs.empty() && coeffs.size() != 4) {
      r.Fail(d_field, "equidistant takes 4 coefficients, not " + std::to_string(coeffs.size()));
    }
    model.distortion = r.MakeDistortion(DistortionModel::kEquidistant, coeffs, d_field);
  } else {
    r.Fail("distortion_model", "unknown ROS distortion model '" + name +
                                   "' (known: plumb_bob, rational_polynomial, equidistant)");
  }
  if (Reader::Has(root, w_field) || Reader::Has(root, h_field)) {
    model.image_size = {r.Int(r.Required(root, w_field, w_field), w_field),
                        r.Int(r.Required(root, h_field, h_field), h_field)};
    if (model.image_size[0] < 0 || model.image_size[1] < 0) r.Fail(w_field, "image size must not be negative");
  }
  if (Reader::Has(root, "camera_name")) info.camera_name = r.String(root["camera_name"], "camera_name");
  const std::string p_field = message ? "P" : "projection_matrix";
  if (Reader::Has(root, p_field)) r.Matrix(root[p_field], p_field, 3, 4);
  const std::string rect_field = message ? "R" : "rectification_matrix";
  if (Reader::Has(root, rect_field)) r.Matrix(root[rect_field], rect_field, 3, 3);
  r.CheckModel(model, k_field + "/" + d_field);
  return info;
}

void WriteRosCameraInfo(const CameraModel& model, const std::string& camera_name, const std::string& path) {
  CheckWritable(model, path);
  std::string dm = "plumb_bob";
  std::vector<double> coeffs = model.distortion.coeffs;
  if (model.distortion.model == DistortionModel::kEquidistant) {
    dm = "equidistant";
  } else if (coeffs.size() == 8) {
    dm = "rational_polynomial";
  } else {
    coeffs.resize(5, 0.0);  // plumb_bob always has 5 (k1 k2 p1 p2 k3)
  }
  const std::vector<double> k = FileMatrix(model);
  const std::vector<double> p = {k[0], 0, k[2], 0, 0, k[4], k[5], 0, 0, 0, 1, 0};
  std::ostringstream o;
  o << "image_width: " << model.image_size[0] << "\nimage_height: " << model.image_size[1] << "\n"
    << "camera_name: " << (camera_name.empty() ? "camera" : camera_name) << "\n"
    << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " << NumList(k) << "\n"
    << "distortion_model: " << dm << "\n"
    << "distortion_coefficients:\n  rows: 1\n  cols: " << coeffs.size() << "\n  data: " << NumList(coeffs) << "\n"
    << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: " << NumList(p) << "\n";
  WriteText(o.str(), path);
}

// ---- Kalibr camchain ----

std::vector<KalibrCamera> ReadKalibrCamchain(const std::string& path) {
  const Reader r(path);
  const YAML::Node& root = r.root();
  std::vector<KalibrCamera> cameras;
  for (int i = 0; Reader::Has(root, "cam" + std::to_string(i)); ++i) {
    KalibrCamera cam;
    cam.name = "cam" + std::to_string(i);
    const YAML::Node n = root[cam.name];
    const std::string f = cam.name + ".";
    const std::string projection = r.String(r.Required(n, "camera_model", f + "camera_model"), f + "camera_model");
    if (projection != "pinhole") {
      r.Fail(f + "camera_model", "'" + projection + "' is not supported (only pinhole)");
    }
    const std::vector<double> in = r.List(r.Required(n, "intrinsics", f + "intrinsics"), f + "intrinsics");
    if (in.size() != 4) r.Fail(f + "intrinsics", "pinhole takes 4 values [fu, fv, pu, pv], not " + std::to_string(in.size()));
    cam.model.K = {in[0], in[1], in[2] + kFilePixelOffset, in[3] + kFilePixelOffset};
    const std::string dm = r.String(r.Required(n, "distortion_model", f + "distortion_model"), f + "distortion_model");
    std::vector<double> coeffs;
    if (Reader::Has(n, "distortion_coeffs")) coeffs = r.List(n["distortion_coeffs"], f + "distortion_coeffs");
    if (dm == "radtan" || dm == "equidistant") {
      if (coeffs.size() != 4) {
        r.Fail(f + "distortion_coeffs", dm + " takes 4 coefficients, not " + std::to_string(coeffs.size()));
      }
      cam.model.distortion = r.MakeDistortion(
          dm == "radtan" ? DistortionModel::kRadTan : DistortionModel::kEquidistant, coeffs, f + "distortion_coeffs");
    } else if (dm == "none") {
      for (double c : coeffs) {
        if (c != 0) r.Fail(f + "distortion_coeffs", "non-zero although distortion_model is none");
      }
    } else {
      r.Fail(f + "distortion_model", "'" + dm + "' is not supported (radtan, equidistant, none)");
    }
    const std::vector<double> res = r.List(r.Required(n, "resolution", f + "resolution"), f + "resolution");
    // Bounded before the cast to int (a fuzzed 4e98 was undefined behaviour there).
    if (res.size() != 2 || !(res[0] >= 1 && res[0] <= kMaxCalibrationImageSide) ||
        !(res[1] >= 1 && res[1] <= kMaxCalibrationImageSide) || res[0] != std::floor(res[0]) ||
        res[1] != std::floor(res[1])) {
      r.Fail(f + "resolution", "expected [width, height], integers in 1.." + std::to_string(kMaxCalibrationImageSide));
    }
    cam.model.image_size = {static_cast<int>(res[0]), static_cast<int>(res[1])};
    if (Reader::Has(n, "T_cn_cnm1")) {
      const YAML::Node t = n["T_cn_cnm1"];
      if (!t.IsSequence() || t.size() != 4) r.Fail(f + "T_cn_cnm1", "expected a 4×4 matrix (4 rows)");
      Eigen::Matrix4d T;
      for (int row = 0; row < 4; ++row) {
        const std::vector<double> v = r.List(t[row], f + "T_cn_cnm1[" + std::to_string(row) + "]");
        if (v.size() != 4) r.Fail(f + "T_cn_cnm1", "row " + std::to_string(row) + " has " + std::to_string(v.size()) + " values");
        for (int c = 0; c < 4; ++c) T(row, c) = v[c];
      }
      const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
          (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 0) {
        r.Fail(f + "T_cn_cnm1", "not a rigid transform (rotation not orthonormal or last row not [0 0 0 1])");
      }
      cam.T_cn_cnm1 = T;
    }
    if (Reader::Has(n, "rostopic")) cam.rostopic = r.String(n["rostopic"], f + "rostopic");
    r.CheckModel(cam.model, cam.name);
    cameras.push_back(std::move(cam));
  }
  if (cameras.empty()) r.Fail("cam0", "missing (not a Kalibr camchain)");
  return cameras;
}

void WriteKalibrCamchain(const std::vector<KalibrCamera>& cameras, const std::string& path) {
  std::ostringstream o;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const KalibrCamera& cam = cameras[i];
    const CameraModel& m = cam.model;
    CheckWritable(m, path);
    const int n = static_cast<int>(m.distortion.coeffs.size());
    if (m.distortion.model == DistortionModel::kRadTan && n != 4) {
      // k3 = 0 (5 coefficients) fits; anything else does not.
      bool fits = n == 5 && m.distortion.coeffs[4] == 0;
      if (!fits) throw InputError(path + ": cam" + std::to_string(i) + ": Kalibr's radtan has 4 coefficients; this model has " + std::to_string(n));
    }
    std::vector<double> coeffs = m.distortion.coeffs;
    coeffs.resize(4, 0.0);
    o << "cam" << i << ":\n"
      << "  camera_model: pinhole\n"
      << "  intrinsics: " << NumList({m.K[0], m.K[1], m.K[2] - kFilePixelOffset, m.K[3] - kFilePixelOffset}) << "\n"
      << "  distortion_model: " << DistortionModelName(m.distortion.model) << "\n"
      << "  distortion_coeffs: " << NumList(coeffs) << "\n"
      << "  resolution: [" << m.image_size[0] << ", " << m.image_size[1] << "]\n";
    if (cam.T_cn_cnm1) {
      o << "  T_cn_cnm1:\n";
      for (int r = 0; r < 4; ++r) {
        o << "  - " << NumList({(*cam.T_cn_cnm1)(r, 0), (*cam.T_cn_cnm1)(r, 1), (*cam.T_cn_cnm1)(r, 2), (*cam.T_cn_cnm1)(r, 3)}) << "\n";
      }
    }
    if (!cam.rostopic.empty()) o << "  rostopic: " << cam.rostopic << "\n";
  }
  WriteText(o.str(), path);
}

// ---- any format ----

CalibrationFormat DetectCalibrationFormat(const std::string& path) {
  const Reader r(path);
  const YAML::Node& root = r.root();
  if (Reader::Has(root, "cam0") && Reader::Has(root["cam0"], "camera_model")) return CalibrationFormat::kKalibrCamchain;
  if (Reader::Has(root, "K") || Reader::Has(root, "D") || Reader::Has(root, "camera_name") ||
      Reader::Has(root, "projection_matrix")) {
    return CalibrationFormat::kRosCameraInfo;
  }
  if (Reader::Has(root, "distortion_model") && root["distortion_model"].IsScalar()) {
    const std::string name = root["distortion_model"].Scalar();
    if (name == "plumb_bob" || name == "rational_polynomial") return CalibrationFormat::kRosCameraInfo;
  }
  return CalibrationFormat::kOpenCv;
}

CameraModel ReadCameraCalibration(const std::string& path, const std::string& kalibr_camera) {
  switch (DetectCalibrationFormat(path)) {
    case CalibrationFormat::kOpenCv:
      return ReadOpenCvCalibration(path);
    case CalibrationFormat::kRosCameraInfo:
      return ReadRosCameraInfo(path).model;
    case CalibrationFormat::kKalibrCamchain: {
      const std::vector<KalibrCamera> cams = ReadKalibrCamchain(path);
      if (kalibr_camera.empty()) {
        if (cams.size() != 1) {
          throw InputError(path + ": a Kalibr camchain with " + std::to_string(cams.size()) +
                           " cameras: say which one (in a rig YAML: 'intrinsics: <file>#cam1')");
        }
        return cams[0].model;
      }
      for (const KalibrCamera& c : cams) {
        if (c.name == kalibr_camera) return c.model;
      }
      throw InputError(path + ": " + kalibr_camera + ": no such camera in the camchain");
    }
  }
  RIGRECON_CHECK(false) << "unreachable";
  return {};
}

}  // namespace rigrecon::camera
