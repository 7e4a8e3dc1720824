#include "io/json_util.h"

#include <cmath>
#include <cstdio>
#include <string_view>
#include <fstream>
#include <sstream>

#include "common/check.h"

namespace rigrecon::io {

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path + "' for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError("error reading '" + path + "'");
  return ss.str();
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError("cannot open '" + path + "' for writing");
  out << text;
  out.flush();
  if (!out) throw InputError("error writing '" + path + "'");
}

Json ParseJson(const std::string& text, const std::string& what) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, and out_of_range for numbers such as 1e309
    throw InputError(what + ": invalid JSON: " + e.what());
  }
}

int64_t JsonToUtime(const Json& j, const std::string& what) {
  if (!j.is_number_integer()) throw InputError(what + ": utime must be an integer (µs)");
  if (j.is_number_unsigned() ? j.get<uint64_t>() > static_cast<uint64_t>(kMaxUtime)
                             : (j.get<int64_t>() < 0 || j.get<int64_t>() > kMaxUtime)) {
    throw InputError(what + ": utime " + j.dump() + " is outside 0..2^62 µs");
  }
  return j.get<int64_t>();
}

std::pair<int, int> JsonToImageSize(const Json& j, const std::string& what) {
  const Eigen::VectorXd s = JsonToVector(j, 2, what);
  for (int i = 0; i < 2; ++i) {
    if (!(s[i] >= 1 && s[i] <= kMaxImageSide) || s[i] != std::floor(s[i])) {
      throw InputError(what + ": must be two integers in 1.." + std::to_string(kMaxImageSide));
    }
  }
  return {static_cast<int>(s[0]), static_cast<int>(s[1])};
}

void CheckPixel(const Eigen::Vector2d& uv, int width, int height, const std::string& what) {
  const double limit_u = width > 0 ? kImageMargin * width : kMaxPixelCoordinate;
  const double limit_v = height > 0 ? kImageMargin * height : kMaxPixelCoordinate;
  if (!(std::fabs(uv.x()) <= std::min(limit_u, kMaxPixelCoordinate)) ||
      !(std::fabs(uv.y()) <= std::min(limit_v, kMaxPixelCoordinate))) {
    std::ostringstream os;
    os << what << ": pixel (" << uv.x() << ", " << uv.y() << ") is absurdly far outside the image";
    throw InputError(os.str());
  }
}

namespace {

// nlohmann's layout (dump(indent)): compact when indent < 0, else one member or element per line.
void WriteSeventeenDigits(const Json& j, int indent, int depth, std::string* out) {
  const auto newline = [&](int level) {
    if (indent < 0) return;
    out->push_back('\n');
    out->append(static_cast<std::size_t>(indent * level), ' ');
  };
  switch (j.type()) {
    case Json::value_t::object: {
      if (j.empty()) {
        out->append("{}");
        return;
      }
      out->push_back('{');
      bool first = true;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (!first) out->push_back(',');
        first = false;
        newline(depth + 1);
        out->append(Json(it.key()).dump(-1, ' ', false, Json::error_handler_t::replace));
        out->append(indent < 0 ? ":" : ": ");
        WriteSeventeenDigits(it.value(), indent, depth + 1, out);
      }
      newline(depth);
      out->push_back('}');
      return;
    }
    case Json::value_t::array: {
      if (j.empty()) {
        out->append("[]");
        return;
      }
      out->push_back('[');
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (i > 0) out->push_back(',');
        newline(depth + 1);
        WriteSeventeenDigits(j[i], indent, depth + 1, out);
      }
      newline(depth);
      out->push_back(']');
      return;
    }
    case Json::value_t::number_float: {
      const double v = j.get<double>();
      if (!std::isfinite(v)) {
        out->append("null");
        return;
      }
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      out->append(buf);
      if (std::string_view(buf).find_first_of(".e") == std::string_view::npos) out->append(".0");
      return;
    }
    default:
      out->append(j.dump(-1, ' ', false, Json::error_handler_t::replace));
  }
}

}  // namespace

std::string DumpJson(const Json& j, int indent, JsonNumbers numbers) {
  if (numbers == JsonNumbers::kShortest) return j.dump(indent, ' ', false, Json::error_handler_t::replace);
  std::string out;
  WriteSeventeenDigits(j, indent, 0, &out);
  return out;
}

Eigen::VectorXd JsonToVector(const Json& j, int size, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != size) {
    throw InputError(what + ": expected an array of " + std::to_string(size) + " numbers");
  }
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    if (!j[i].is_number()) throw InputError(what + ": element " + std::to_string(i) + " is not a number");
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i])) throw InputError(what + ": element " + std::to_string(i) + " is not finite");
    // Finite but absurd (1e308): its square overflows in any norm, so a result would be inf or "0 error".
    if (std::fabs(v[i]) > kMaxJsonMagnitude) {
      std::ostringstream os;
      os << what << ": element " << i << " is absurdly large (" << v[i] << ")";
      throw InputError(os.str());
    }
  }
  return v;
}

Eigen::MatrixXd JsonToMatrix(const Json& j, int rows, int cols, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != rows) {
    throw InputError(what + ": expected " + std::to_string(rows) + " rows of " + std::to_string(cols));
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    m.row(r) = JsonToVector(j[r], cols, what + " row " + std::to_string(r)).transpose();
  }
  return m;
}

Json VectorToJson(const Eigen::VectorXd& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

Json MatrixToJson(const Eigen::MatrixXd& m) {
  Json j = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) j.push_back(VectorToJson(m.row(r).transpose()));
  return j;
}

void RequireFormat(const Json& j, const std::string& expected, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": top level is not a JSON object");
  const auto it = j.find("format");
  if (it == j.end() || !it->is_string()) throw InputError(what + ": missing \"format\" (expected \"" + expected + "\")");
  if (it->get<std::string>() != expected) {
    throw InputError(what + ": format is \"" + it->get<std::string>() + "\", expected \"" + expected + "\"");
  }
}

// "distortion": {"model": "radtan" | "equidistant", "coeffs": [...]} (docs/formats.md).
camera::Distortion ParseDistortionJson(const Json& d, const std::string& what) {
  if (!d.is_object() || !d.contains("model") || !d["model"].is_string()) {
    throw InputError(what + ": distortion: expected {\"model\": \"radtan\" | \"equidistant\", \"coeffs\": [...]}");
  }
  camera::Distortion out;
  const std::string name = d["model"].get<std::string>();
  if (!camera::ParseDistortionModel(name, &out.model)) {
    throw InputError(what + ": distortion.model: unknown model '" + name + "' (radtan, equidistant, none)");
  }
  if (!d.contains("coeffs") || !d["coeffs"].is_array()) {
    if (out.model == camera::DistortionModel::kNone) return out;
    throw InputError(what + ": distortion.coeffs: missing array");
  }
  const int n = static_cast<int>(d["coeffs"].size());
  if (!camera::IsValidCoeffCount(out.model, n)) {
    throw InputError(what + ": distortion.coeffs: " + name + " takes " +
                     (out.model == camera::DistortionModel::kRadTan ? "4, 5 or 8" : out.model == camera::DistortionModel::kNone ? "0" : "4") +
                     " coefficients, not " + std::to_string(n));
  }
  const Eigen::VectorXd c = JsonToVector(d["coeffs"], n, what + " distortion.coeffs");
  out.coeffs.assign(c.data(), c.data() + n);
  return out;
}


Json DistortionToJson(const camera::Distortion& d) {
  return {{"model", camera::DistortionModelName(d.model)}, {"coeffs", d.coeffs}};
}

}  // namespace rigrecon::io
