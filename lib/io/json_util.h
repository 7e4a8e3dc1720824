// Helpers shared by the JSON readers and writers: Eigen <-> nested arrays with checked shapes, and reading a
// whole file. All errors are rigrecon::InputError naming the file and the field.
#pragma once

#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "camera/camera_model.h"

namespace rigrecon::io {

using Json = nlohmann::json;

std::string ReadTextFile(const std::string& path);   // throws InputError
void WriteTextFile(const std::string& path, const std::string& text);  // throws InputError
Json ParseJson(const std::string& text, const std::string& what);      // throws InputError

// Fixed-size vector / matrix from a JSON array (matrix: array of rows). Throws InputError naming `what`.
Eigen::VectorXd JsonToVector(const Json& j, int size, const std::string& what);
Eigen::MatrixXd JsonToMatrix(const Json& j, int rows, int cols, const std::string& what);
Json VectorToJson(const Eigen::VectorXd& v);
Json MatrixToJson(const Eigen::MatrixXd& m);
// Checks j["format"] == expected; throws InputError otherwise.
void RequireFormat(const Json& j, const std::string& expected, const std::string& what);

// A camera's lens distortion, {"model": "radtan" | "equidistant", "coeffs": [...]} (docs/formats.md
// "Observations"); `what` names the camera in errors.
camera::Distortion ParseDistortionJson(const Json& j, const std::string& what);
Json DistortionToJson(const camera::Distortion& d);

}  // namespace rigrecon::io
