// Reference-plane result JSON (`rigrecon.refplane_result/1`, docs/formats.md), and the conversion of an
// observations file into solver views. The reconstruction service publishes the same content on LCM.
//
// Beyond the fields of docs/formats.md the writer adds the diagnostics of RefPlaneResult (dropped points and
// views, null-space dimension, smallest singular values, visibility rank, path, timings). "points" holds the
// off-plane points only; points with homogeneous coordinate 0 in the solver frame (the four reference points
// in projective mode and the excluded near-plane points) are in "plane_points" as [x, y, w].
#pragma once

#include <array>
#include <string>
#include <vector>

#include "io/observations.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

std::string RefPlaneResultToJson(const RefPlaneResult& result);
void WriteRefPlaneResult(const RefPlaneResult& result, const std::string& path);  // throws InputError
// Reads what RefPlaneResultToJson writes (diagnostic extras optional). Throws InputError.
RefPlaneResult ParseRefPlaneResult(const std::string& json_text, const std::string& what = "refplane result");
RefPlaneResult ReadRefPlaneResult(const std::string& path);

// Each entry of obs.frames is one view. metric: View::K from the camera's K (throws InputError when missing).
std::vector<View> ViewsFromObservations(const io::Observations& obs, bool with_intrinsics);

// "20:0,20:1,20:2,20:3" or a tag id alone ("20" = its four corners in libapriltag's order). Throws InputError.
std::array<std::string, 4> ParseReferenceIds(const std::string& text);

Eigen::Matrix3d IntrinsicsMatrix(const Eigen::Vector4d& fx_fy_cx_cy);

}  // namespace rigrecon::refplane
