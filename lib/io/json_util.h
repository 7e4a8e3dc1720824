// Helpers shared by the JSON readers and writers: Eigen <-> nested arrays with checked shapes, and reading a
// whole file. All errors are rigrecon::InputError naming the file and the field.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "camera/camera_model.h"
#include "common/check.h"

namespace rigrecon::io {

using Json = nlohmann::json;

std::string ReadTextFile(const std::string& path);   // throws InputError
void WriteTextFile(const std::string& path, const std::string& text);  // throws InputError
Json ParseJson(const std::string& text, const std::string& what);      // throws InputError
// How DumpJson writes floating-point numbers: kShortest, the shortest text that reads back to the same double
// (nlohmann's own); kSeventeenDigits, 17 significant digits (printf "%.17g", with ".0" kept on integral values
// so they read back as floats) — what result files promise (docs/formats.md "Numbers"). Both are lossless.
enum class JsonNumbers { kShortest, kSeventeenDigits };
// The one way rigrecon writes JSON: like j.dump(indent), but a string that is not valid UTF-8 (a channel name
// or file name from outside) has its bad bytes replaced by U+FFFD instead of throwing type_error.316.
// Non-finite floats are written as null, as nlohmann does.
std::string DumpJson(const Json& j, int indent = -1, JsonNumbers numbers = JsonNumbers::kShortest);

// Fixed-size vector / matrix from a JSON array (matrix: array of rows), every element finite and at most
// kMaxJsonMagnitude. Throws InputError naming `what`.
Eigen::VectorXd JsonToVector(const Json& j, int size, const std::string& what);
Eigen::MatrixXd JsonToMatrix(const Json& j, int rows, int cols, const std::string& what);
Json VectorToJson(const Eigen::VectorXd& v);
Json MatrixToJson(const Eigen::MatrixXd& m);
// Bounds of what the readers accept (SECURITY.md "Files"): a time in µs within [0, 2^62] (an unsigned
// 18446744073709551615 no longer wraps to -1), an image side in 1..kMaxImageSide, a pixel coordinate within
// kMaxPixelCoordinate (and, when the image size is known, within kImageMargin image sizes of the image).
constexpr int64_t kMaxUtime = int64_t{1} << 62;
constexpr int kMaxImageSide = 16384;
constexpr double kMaxPixelCoordinate = 1e6;
constexpr double kImageMargin = 10.0;
constexpr double kMaxJsonMagnitude = 1e100;  // any number of a vector or matrix (JsonToVector, JsonToMatrix)
int64_t JsonToUtime(const Json& j, const std::string& what);        // throws InputError
// [width, height], integers in 1..kMaxImageSide.
std::pair<int, int> JsonToImageSize(const Json& j, const std::string& what);
// Throws InputError unless (u, v) is a plausible pixel of a width x height image (0 = size unknown).
void CheckPixel(const Eigen::Vector2d& uv, int width, int height, const std::string& what);
// Runs `parse`, turning nlohmann's own exceptions (type_error, out_of_range e.g. 1e309) into InputError.
template <class F>
auto GuardJson(const std::string& what, F&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(what + ": " + e.what());
  }
}
// Checks j["format"] == expected; throws InputError otherwise.
void RequireFormat(const Json& j, const std::string& expected, const std::string& what);

// A camera's lens distortion, {"model": "radtan" | "equidistant", "coeffs": [...]} (docs/formats.md
// "Observations"); `what` names the camera in errors.
camera::Distortion ParseDistortionJson(const Json& j, const std::string& what);
Json DistortionToJson(const camera::Distortion& d);

}  // namespace rigrecon::io
