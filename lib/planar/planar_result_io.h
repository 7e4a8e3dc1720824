// Planar results (planar_pipeline.h) as JSON (`rigrecon.planar_result/1`, docs/formats.md): the one writer and
// reader, used by `rigrecon-solve planar`, the reconstruction service (--out-json), `rigrecon-eval planar` and
// `rigrecon-plot`. Keys are written in the order of docs/formats.md; the diagnostics of the steps are not written.
#pragma once

#include <string>
#include <vector>

#include "io/groundtruth.h"
#include "planar/planar_pipeline.h"

namespace rigrecon::planar {

std::string PlanarResultToJson(const PlanarResult& result);  // ends without a newline
// Throws InputError naming the problem (wrong format tag, missing field, unknown status or ambiguity).
PlanarResult ParsePlanarResult(const std::string& json_text, const std::string& what = "planar result");
PlanarResult ReadPlanarResult(const std::string& path);                       // throws InputError
void WritePlanarResult(const PlanarResult& result, const std::string& path);  // throws InputError; adds a newline

// Ground truth -> solution layout for scoring (cameras' P_affine, object points by id for every camera, object
// frames). Throws InputError when a camera has no P_affine.
PlanarMotionSolution TruthToSolution(const io::GroundTruth& gt);
// Ground truth -> the perspective solver's layout (docs/math.md §D.3) in the truth's axis frame (axis e3): every
// camera's T_camera_rig and intrinsics, every object point for every camera (scoring matches by id), the object
// frames. Throws InputError when a camera is not perspective (no K or T_camera_world).
PerspectivePlanarSolution TruthToPerspectiveSolution(const io::GroundTruth& gt,
                                                     std::vector<camera::CameraModel>* intrinsics = nullptr);

}  // namespace rigrecon::planar
