#include "planar/planar_cli.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>

#include "common/check.h"
#include "common/cli_main.h"
#include "interop/tag_roles.h"
#include "io/json_util.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_window.h"
#include "planar/planar_alignment.h"
#include "planar/planar_result_io.h"
#include "timesync/perspective_offsets.h"
#include "timesync/synchronise.h"

namespace rigrecon::planar {

int RunSolveCommand(const std::string& in, const std::string& out, bool refine, double noise_sigma, bool use_up,
                    const PlanarSolveTimeOffsets& time_offsets, const PlanarSolveModel& model) {
  return RunSolveCommand(io::ReadObservations(in), out, refine, noise_sigma, use_up, time_offsets, model);
}

int RunSolveCommand(io::Observations obs, const std::string& out, bool refine, double noise_sigma, bool use_up,
                    const PlanarSolveTimeOffsets& time_offsets, const PlanarSolveModel& model) {
  const PlanarCameraModel camera_model = ChooseCameraModel(model.model, obs);  // throws: exit 2
  if (!(model.tag_size >= 0.0) || !std::isfinite(model.tag_size)) throw InputError("--tag-size must be >= 0");
  std::map<std::string, PlanarClockOffset> clock_offsets;
  if (time_offsets.estimate) {
    timesync::TimeOffsetOptions to;
    to.max_offset_us = time_offsets.max_offset_us;
    to.Check();
    timesync::TimeOffsetSummary ts;
    io::Observations synchronised;
    bool ok = false;
    if (camera_model == PlanarCameraModel::kPerspective) {
      // The affine estimate as the start, refined in the perspective model (docs/math.md §D.5).
      timesync::PerspectiveOffsetOptions po;
      po.max_offset_us = time_offsets.max_offset_us;
      po.Check();
      PlanarPipelineOptions so;
      so.camera_model = camera_model;
      so.intrinsics = IntrinsicsOf(obs);
      so.tag_size = model.tag_size;
      so.Check();
      timesync::PerspectiveOffsetSummary ps;
      ok = timesync::EstimatePerspectiveOffsets(obs, po, so, &ps, &synchronised);
      std::printf("planar: perspective start: %s\n", ps.start.BriefReport().c_str());
      std::printf("planar: %s\n", ps.BriefReport().c_str());
      ts = ps.offsets;
    } else {
      ok = timesync::EstimateAndSynchronise(obs, to, &ts, &synchronised);
      std::printf("planar: %s\n", ts.BriefReport().c_str());
    }
    if (!ok) {  // the time-offset status (docs/formats.md): no frames, no cameras
      io::Json j;
      j["format"] = "rigrecon.planar_result/1";
      j["status"] = timesync::StatusName(ts.status);
      j["message"] = ts.message;
      j["frames"] = io::Json::array();
      j["cameras"] = io::Json::array();
      io::WriteTextFile(out, io::DumpJson(j, 1) + "\n");
      std::fprintf(stderr, "rigrecon-solve planar: %s: %s\n", timesync::StatusName(ts.status), ts.message.c_str());
      return 1;
    }
    for (const auto& c : ts.cameras) clock_offsets[c.id] = {c.offset_us, c.std_us};
    obs = std::move(synchronised);
  }
  const PlanarProblemBuild build = BuildPlanarProblem(obs);
  if (!build.ok) throw InputError(build.message);
  // One line per camera ("cam0/12:3" entries grouped by camera), not one per point.
  std::map<std::string, std::string> dropped_by_camera;
  std::map<std::string, int> dropped_count;
  for (const auto& d : build.dropped_detail) {
    const std::size_t slash = d.find('/');
    const std::string camera = d.substr(0, slash);
    dropped_by_camera[camera] += " " + (slash == std::string::npos ? d : d.substr(slash + 1));
    ++dropped_count[camera];
  }
  for (const auto& [camera, ids] : dropped_by_camera) {
    std::fprintf(stderr, "rigrecon-solve planar: %s: dropped %d point(s) missing from some frame:%s\n",
                 camera.c_str(), dropped_count[camera], ids.c_str());
  }
  PlanarPipelineOptions options;
  options.motion.pixel_noise_sigma = noise_sigma;
  options.motion.resolve_axis_sign = use_up;
  options.refine = refine;
  options.camera_model = camera_model;
  if (camera_model == PlanarCameraModel::kPerspective) {
    options.intrinsics = IntrinsicsOf(obs);
    options.tag_size = model.tag_size;
  }
  options.Check();
  PlanarResult result = SolvePlanarWindow(build.problem, options);
  AttachProblemBuild(build, &result);
  if (result.refinement && !result.refinement->success)
    std::fprintf(stderr, "rigrecon-solve planar: refinement failed: %s\n", result.refinement->message.c_str());
  result.clock_offsets = clock_offsets;
  WritePlanarResult(result, out);
  if (result.model == PlanarCameraModel::kPerspective)
    std::printf("planar: model perspective, units %s%s\n", result.units.c_str(),
                result.perspective ? (", " + result.perspective->BriefReport()).c_str() : "");
  std::printf("planar: status %s, F=%d K=%d N=%d, RMS %.4g px (closed form %.4g px), trig s14/s1 %.3g, %.3f ms%s%s\n",
              StatusName(result.status), result.closed_form.num_frames, result.closed_form.num_cameras,
              result.closed_form.num_points, result.rms_px, result.rms_closed_form_px, result.trig_conditioning,
              result.solve_time_ms, result.message.empty() ? "" : "\n  ", result.message.c_str());
  return result.ok() ? 0 : 1;
}

namespace {

// The keys both eval JSON files end with, then the file.
template <typename Errors>
void WriteEvalJson(const Errors& e, double rms_px, const std::string& path, io::Json* j) {
  (*j)["num_frames"] = e.num_frames;
  (*j)["num_points"] = e.num_points;
  (*j)["num_cameras"] = e.num_cameras;
  (*j)["rms_px"] = rms_px;
  io::WriteTextFile(path, io::DumpJson(*j, 1) + "\n");
}

// A perspective result (docs/math.md §D.3 gauge, perspective_eval.h): metric results are scored with the scale
// fixed (positions in metres), others after fitting it (positions relative to each camera's distance).
int RunPerspectiveEval(const PlanarResult& result, const io::GroundTruth& gt, const std::string& result_path,
                       const std::string& truth_path, const std::string& json_out) {
  PerspectivePlanarSolution estimate;
  std::vector<camera::CameraModel> intrinsics;
  if (!ToPerspectiveSolution(result.solution, &estimate, &intrinsics))
    throw InputError(result_path + ": a camera of the perspective result has no K / T_camera_rig");
  const PerspectivePlanarSolution truth = TruthToPerspectiveSolution(gt);
  const bool metric = result.units == "m" && gt.units == "m";
  const PerspectiveErrors e = EvaluatePerspectiveSolution(estimate, truth, /*fixed_scale=*/metric);
  if (!e.valid) throw InputError("cannot score " + result_path + " against " + truth_path + ": " + e.message);
  const char* u = metric ? "m" : "truth units";
  std::printf("planar eval (perspective, docs/math.md §D.3 alignment, %s, scale %.9g): %d frames, %d points, %d cameras\n",
              metric ? "metric: scale not fitted" : "scale fitted", e.scale, e.num_frames, e.num_points, e.num_cameras);
  std::printf("  motion:  angle max %.4g deg, rms %.4g deg; trajectory rms %.4g %s, rel %.4g\n",
              e.angle_max_rad * 180.0 / M_PI, e.angle_rms_rad * 180.0 / M_PI, e.t_rms, u, e.t_rel);
  std::printf("  points:  rms %.4g %s, rel %.4g\n", e.points_rms, u, e.points_rel);
  if (metric)
    std::printf("  cameras: orientation max %.4g deg, position max %.4g mm (rel %.4g of the distance)\n",
                e.camera_orientation_max_deg, 1000.0 * e.camera_position_max, e.camera_position_rel_max);
  else
    std::printf("  cameras: orientation max %.4g deg, position max rel %.4g of the distance\n",
                e.camera_orientation_max_deg, e.camera_position_rel_max);
  std::printf("  rms %.4g px\n", result.rms_px);
  if (!json_out.empty()) {
    io::Json j;
    j["format"] = "rigrecon.planar_eval/1";
    j["model"] = "perspective";
    j["result_status"] = StatusName(result.status);
    j["units"] = metric ? "m" : "relative";
    j["scale"] = e.scale;
    j["angle_max_rad"] = e.angle_max_rad;
    j["angle_rms_rad"] = e.angle_rms_rad;
    j["t_rms"] = e.t_rms;
    j["t_rel"] = e.t_rel;
    j["points_rms"] = e.points_rms;
    j["points_rel"] = e.points_rel;
    j["camera_orientation_max_deg"] = e.camera_orientation_max_deg;
    if (metric) j["camera_position_max_m"] = e.camera_position_max;
    j["camera_position_rel_max"] = e.camera_position_rel_max;
    WriteEvalJson(e, result.rms_px, json_out, &j);
  }
  return 0;
}

}  // namespace

int RunEvalCommand(const std::string& result_path, const std::string& truth_path, const std::string& json_out) {
  const PlanarResult result = ReadPlanarResult(result_path);
  const io::GroundTruth gt = io::ReadGroundTruth(truth_path);
  if (!result.ok())
    std::printf("planar eval: result status %s: %s\n", StatusName(result.status), result.message.c_str());
  if (result.model == PlanarCameraModel::kPerspective) return RunPerspectiveEval(result, gt, result_path, truth_path, json_out);
  const PlanarMotionSolution truth = TruthToSolution(gt);
  const PlanarErrors e = EvaluatePlanarSolution(result.solution, truth);
  if (!e.valid) throw InputError("cannot score " + result_path + " against " + truth_path + ": " + e.message);
  std::printf("planar eval (MATH A.9 alignment, eps %+d, scale %.6g): %d frames, %d points, %d cameras\n", e.eps,
              e.scale, e.num_frames, e.num_points, e.num_cameras);
  std::printf("  motion:  angle max %.4g rad, rms %.4g rad; translation rel %.4g\n", e.angle_max_rad, e.angle_rms_rad,
              e.t_rel);
  std::printf("  points:  rel %.4g\n", e.points_rel);
  std::printf("  cameras: rel %.4g, translation rel %.4g\n", e.camera_rel, e.camera_translation_rel);
  std::printf("  rms %.4g px (closed form %.4g px)\n", result.rms_px, result.rms_closed_form_px);
  if (!json_out.empty()) {
    io::Json j;
    j["format"] = "rigrecon.planar_eval/1";
    j["result_status"] = StatusName(result.status);
    j["eps"] = e.eps;
    j["scale"] = e.scale;
    j["angle_max_rad"] = e.angle_max_rad;
    j["angle_rms_rad"] = e.angle_rms_rad;
    j["t_rel"] = e.t_rel;
    j["points_rel"] = e.points_rel;
    j["camera_rel"] = e.camera_rel;
    j["camera_translation_rel"] = e.camera_translation_rel;
    WriteEvalJson(e, result.rms_px, json_out, &j);
  }
  return 0;
}

void RegisterSolveCommand(CLI::App& app) {
  struct Args {
    interop::SolveInput input;
    std::string out;
    bool refine = false, no_up = false;
    double noise_sigma = 0.0;
    PlanarSolveTimeOffsets time_offsets;
    PlanarSolveModel model;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("planar", "planar-motion solver (Angst & Pollefeys, rank 5; docs/math.md §A)");
  SetCliExample(*cmd, "rigrecon-solve planar --in demo-out/rig/observations.json --out R.json --refine");
  interop::AddSolveInputOptions(cmd, &args->input);  // --in (any input format), --config, --object-ids
  cmd->add_option("--out", args->out, "result JSON (rigrecon.planar_result/1)")->required();
  cmd->add_flag("--refine", args->refine, "nonlinear refinement after the closed form");
  cmd->add_option("--noise-sigma", args->noise_sigma, "pixel noise (px) to judge degeneracy; 0 = estimate");
  cmd->add_flag("--no-up", args->no_up, "do not resolve the per-camera axis sign by 'axis points up in the image'");
  cmd->add_flag("--estimate-time-offsets", args->time_offsets.estimate,
                "estimate each camera's clock offset from its tracks (docs/math.md §D.2), then solve synchronised");
  cmd->add_option("--max-offset-us", args->time_offsets.max_offset_us,
                  "bound on |clock offset| relative to the first camera (µs)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--model", args->model.model,
                  "camera model: perspective (K and lens of every camera, docs/math.md §D.3), affine (§A), auto "
                  "(perspective when every camera has K)")
      ->check(CLI::IsMember({"perspective", "affine", "auto"}));
  cmd->add_option("--tag-size", args->model.tag_size,
                  "object tags' border square side (m): metric scale from tag corners (perspective); default: the "
                  "--config rig YAML's tags.object_tag_size")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args]() {
    std::string note;
    args->input.raw_times = args->time_offsets.estimate;  // the estimator wants every camera's own samples
    io::Observations obs = interop::LoadSolveInput(args->input, /*object_only=*/true, &note);
    std::fprintf(stderr, "rigrecon-solve planar: %s\n", note.c_str());
    PlanarSolveModel model = args->model;
    if (!args->input.config.empty()) {  // the rig YAML's intrinsics for cameras without K, its tag size
      const config::RigConfig rig = config::LoadRigConfig(args->input.config);
      if (model.tag_size == 0.0) model.tag_size = rig.tags.object_tag_size;
      for (auto& c : obs.cameras) {
        const config::CameraConfig* cc = rig.FindCamera(c.id);
        if (c.K || cc == nullptr || !cc->model) continue;
        c.K = Eigen::Vector4d(cc->model->K[0], cc->model->K[1], cc->model->K[2], cc->model->K[3]);
        c.distortion = cc->model->distortion;
        if (c.width == 0) std::tie(c.width, c.height) = std::pair(cc->model->image_size[0], cc->model->image_size[1]);
      }
    }
    SetExitCodeOfLastCommand(
        RunSolveCommand(obs, args->out, args->refine, args->noise_sigma, !args->no_up, args->time_offsets, model));
  });
}

void RegisterEvalCommand(CLI::App& app) {
  struct Args {
    std::string result, truth, json;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("planar", "score a planar result against ground truth (docs/math.md §A.9)");
  SetCliExample(*cmd, "rigrecon-eval planar --result R.json --truth demo-out/groundtruth.json");
  cmd->add_option("--result", args->result, "result JSON (rigrecon.planar_result/1)")->required();
  cmd->add_option("--truth", args->truth, "ground truth JSON (rigrecon.groundtruth/1)")->required();
  cmd->add_option("--json", args->json, "write the errors as JSON here");
  cmd->callback([args]() { SetExitCodeOfLastCommand(RunEvalCommand(args->result, args->truth, args->json)); });
}

}  // namespace rigrecon::planar
