#include "refplane/refplane_cli.h"

#include <cstdio>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>

#include "common/check.h"
#include "common/cli_main.h"
#include "io/groundtruth.h"
#include "interop/detections.h"
#include "io/json_util.h"
#include "io/observations.h"
#include "refplane/refplane_alignment.h"
#include "refplane/refplane_calibration.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_reference.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_result_io.h"
#include "refplane/refplane_vanishing_io.h"
#include "refplane/refplane_weighting.h"

namespace rigrecon::refplane {

// --metric: K_j comes from the observations file, R_j (R_camera_world) from one of
//  - the reference's known geometry (refplane_reference.h): --reference-geometry gives the plane coordinates of
//    the four reference points (any quadrilateral), else they are a square tag of side --reference-size
//    (libapriltag corner order). With K known each view's homography of the reference gives its pose; the
//    images are checked against the declared geometry (exit 2 naming the reference when they contradict it).
//    The world frame is the reference's plane frame (for a tag: x towards corner 1 from 0, y towards corner 0
//    from 3, z = x cross y), its unit the geometry's; the gauge puts the reconstructed reference points on the
//    declared ones (least-squares scale and translation).
//  - --vanishing-points VP.json (refplane_vanishing_io.h): K_j and R_j from three orthogonal directions per view
//    (refplane_calibration.h; intrinsics per view unless --constant-intrinsics); the world frame is the
//    directions' frame, centred on the points, RMS radius 1 (the images give no scale).
// The linear method then runs with p' = R^T K^-1 x (B.7) and the reference points are ordinary points.
int RunSolveCommand(const SolveCommandArgs& a) {
  const io::Observations obs = interop::LoadObservationsAnyFormat(a.in);  // observations, capture lines or a log
  const std::array<std::string, 4> reference = ParseReferenceIds(a.reference);
  std::vector<View> views = ViewsFromObservations(obs, a.metric && a.vanishing_points.empty());
  // Cameras with a distortion model (docs/math.md §B.13): undistorted pixels of the same K, rows of S whitened
  // by the propagated corner covariance, the refinement fitted in raw pixels. Pinhole cameras are unchanged.
  if (const auto lenses = LensesFromObservations(obs); !lenses.empty()) {
    LensWeightingOptions lw;
    if (a.sigma > 0) lw.pixel_sigma = a.sigma;
    LensWeightingSummary ls;
    views = UndistortViews(views, lenses, lw, &ls);
    std::fprintf(stderr, "lens: %zu camera(s) with distortion, %d of %d corners undistorted, max noise gain %.3g%s%s\n",
                 lenses.size(), ls.num_undistorted, ls.num_observations, ls.max_noise_gain,
                 ls.dropped.empty() ? "" : ", dropped e.g. ", ls.dropped.empty() ? "" : ls.dropped[0].c_str());
  }
  RefPlaneOptions o;
  if (a.path == "dense") {
    o.path = SolverPath::kDense;
  } else if (a.path == "sparse") {
    o.path = SolverPath::kSparse;
  } else if (a.path != "auto") {
    throw InputError("--path must be auto, dense or sparse");
  }
  if (a.near_plane == "none") {
    o.near_plane = NearPlaneMode::kNone;
  } else if (a.near_plane == "threshold") {
    o.near_plane = NearPlaneMode::kThreshold;
  } else if (a.near_plane != "iterative") {
    throw InputError("--near-plane must be none, iterative or threshold");
  }
  if (a.unit_rays) o.weighting = Weighting::kUnitRays;
  o.pixel_sigma = a.sigma;
  if (a.max_predicted_error > 0) o.max_predicted_error = a.max_predicted_error;
  if (!a.vanishing_points.empty()) {
    // K and R from the vanishing points (metric mode implied).
    VanishingCalibrationOptions vo;
    vo.intrinsics = a.constant_intrinsics ? IntrinsicsMode::kConstantJoint : IntrinsicsMode::kPerView;
    const std::vector<VanishingPoints> vps = MatchVanishingPoints(views, ReadVanishingPoints(a.vanishing_points),
                                                                  a.vanishing_points);
    const VanishingCalibration cal = CalibrateViewsFromVanishingPoints(views, vps, reference, vo);
    if (!cal.ok()) throw InputError(a.vanishing_points + ": " + cal.message);
    views = cal.views;
    o.metric = true;
  } else if (a.metric) {
    o.metric = true;
    const ReferenceGeometry g =
        a.reference_geometry.empty() ? SquareReference(a.reference_size) : ParseReferenceGeometry(a.reference_geometry);
    const ReferenceCalibration cal = CalibrateFromReference(&views, reference, g, a.reference_tolerance);
    if (!cal.ok) throw InputError(cal.message);
    o.metric_reference_side = a.reference_size;
    o.reference_world = ReferenceWorldPoints(g);
  }
  o.Check();
  RefPlaneSolver solver(o);
  RefPlaneResult r = solver.Solve(views, reference);
  if (a.refine) {
    // Whenever the linear result is finite and complete, whatever its status (refplane_refinement.h).
    const RefineSummary s = RefineRefPlane(views, &r);
    std::fprintf(stderr, "refine: %s: %s (rms %.6g -> %.6g px), status %s -> %s%s%s\n", RefineOutcomeName(s.outcome),
                 s.message.c_str(), s.rms_before_px, s.rms_after_px, StatusName(s.status_before),
                 StatusName(s.status_after), r.status_change.empty() ? "" : ": ", r.status_change.c_str());
  }
  WriteRefPlaneResult(r, a.out);
  std::printf("refplane: %s%s%s  views %d  points %d  observations %d  rms %.6g px  sv ratio %.4g  predicted error %.3g  %s path  %.2f ms\n",
              r.status_name(), r.message.empty() ? "" : ": ", r.message.c_str(), r.num_views_used, r.num_points_used,
              r.num_observations_used, r.rms_px, r.singular_value_ratio, r.predicted_error, SolverPathName(r.path_used),
              r.timings.total_ms);
  return r.ok() ? 0 : 1;
}

int RunEvalCommand(const EvalCommandArgs& a) {
  const RefPlaneResult r = ReadRefPlaneResult(a.result);
  const io::GroundTruth gt = io::ParseGroundTruth(io::ReadTextFile(a.truth), a.truth);
  std::string mode = a.alignment;
  if (mode == "auto") mode = r.frame_kind == FrameKind::kMetric ? "similarity" : "projective";
  if (mode != "projective" && mode != "similarity") throw InputError("--alignment must be auto, projective or similarity");
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> ep3, tp, ec, tc;
  std::vector<Eigen::Matrix<double, 3, 4>> pe, pt;
  for (const auto& [id, x] : r.points) {
    auto it = gt.world_points.find(id);
    if (it == gt.world_points.end()) continue;
    ep.push_back(x.homogeneous());
    ep3.push_back(x);
    tp.push_back(it->second);
  }
  if (mode == "projective") {
    for (const auto& [id, x] : r.plane_points) {
      auto it = gt.world_points.find(id);
      if (it == gt.world_points.end()) continue;
      ep.push_back((Eigen::Vector4d() << x, 0.0).finished());
      tp.push_back(it->second);
    }
  }
  for (const ViewResult& v : r.views) {
    const io::TruthCamera* c = gt.FindCamera(v.camera);
    if (c == nullptr || !c->T_camera_world || !c->K) continue;
    const Eigen::Matrix3d rot = c->T_camera_world->topLeftCorner<3, 3>();
    const Eigen::Vector3d t = c->T_camera_world->topRightCorner<3, 1>();
    ec.push_back(v.center);
    tc.push_back(-rot.transpose() * t);
    pe.push_back(v.P);
    Eigen::Matrix<double, 3, 4> p;
    p << rot, t;
    pt.push_back(IntrinsicsMatrix(*c->K) * p);
  }
  AlignmentError e = mode == "projective" ? AlignProjective(ep, tp, ec, tc) : AlignSimilarity(ep3, tp, ec, tc, true);
  if (mode == "projective") e.camera_rel = CameraErrorProjective(pe, pt, e.T_truth_est);
  if (!e.ok) throw InputError("too few matching points and cameras between result and truth to align");
  std::printf("refplane eval (%s): points %d  centres %d  points_rel %.3g  centers_rel %.3g  max_rel %.3g%s  rms %.6g px  status %s\n",
              mode.c_str(), e.num_points, e.num_centers, e.points_rel, e.centers_rel, e.max_rel,
              mode == "projective" ? ("  camera_rel " + std::to_string(e.camera_rel)).c_str() : "", r.rms_px,
              r.status_name());
  if (!a.json_out.empty()) {
    io::Json j;
    j["format"] = "rigrecon.refplane_eval/1";
    j["alignment"] = mode;
    j["points_rel"] = e.points_rel;
    j["centers_rel"] = e.centers_rel;
    j["max_rel"] = e.max_rel;
    j["camera_rel"] = e.camera_rel;
    j["num_points"] = e.num_points;
    j["num_centers"] = e.num_centers;
    j["rms_px"] = r.rms_px;
    j["status"] = r.status_name();
    j["T_truth_est"] = io::MatrixToJson(e.T_truth_est);
    io::WriteTextFile(a.json_out, io::DumpJson(j, 1) + "\n");
  }
  if (!r.ok()) return 1;
  return a.max_rel > 0 && !(e.max_rel <= a.max_rel) ? 1 : 0;
}

void RegisterSolveCommand(CLI::App& app) {
  auto args = std::make_shared<SolveCommandArgs>();
  CLI::App* sub = app.add_subcommand("refplane", "Rother-Carlsson reference-plane reconstruction of points and camera centres");
  SetCliExample(*sub, "rigrecon-solve refplane --in demo-out/rig/observations.json --reference 0 --out R.json");
  sub->add_option("--in", args->in,
                  "observations JSON (rigrecon.observations/1), capture JSON lines or an lcm-log; each frame is a view")
      ->required();
  sub->add_option("--reference", args->reference, "four reference point ids ID,ID,ID,ID, or a tag id (its 4 corners)")
      ->required();
  sub->add_option("--out", args->out, "result JSON (rigrecon.refplane_result/1)")->required();
  sub->add_flag("--metric", args->metric, "metric mode: K from the observations, R from the reference square");
  sub->add_option("--reference-size", args->reference_size, "metric: side of the reference square (world units)");
  sub->add_option("--reference-geometry", args->reference_geometry,
                  "metric: plane coordinates x0,y0,x1,y1,x2,y2,x3,y3 of the 4 reference points (any quadrilateral)");
  sub->add_option("--reference-tolerance", args->reference_tolerance,
                  "metric: refuse when the declared reference reprojects worse than this, median RMS px (default 2)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--vanishing-points", args->vanishing_points,
                  "metric: K and R per view from vanishing points (rigrecon.vanishing_points/1, docs/formats.md)");
  sub->add_flag("--constant-intrinsics", args->constant_intrinsics,
                "with --vanishing-points: one K for all views (joint least squares)");
  sub->add_flag("--refine", args->refine, "bundle adjustment of the linear result (Ceres)");
  sub->add_option("--path", args->path, "null-space solver: auto | dense | sparse");
  sub->add_option("--near-plane", args->near_plane, "near-plane points: iterative | threshold | none");
  sub->add_flag("--unit-rays", args->unit_rays, "the paper's unit-ray cost only (no re-weighting)");
  sub->add_option("--sigma", args->sigma, "pixel noise (px) the status assumes; 0: estimated from the residuals")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-predicted-error", args->max_predicted_error,
                  "ILL_CONDITIONED above this predicted relative 3-D error (docs/math.md B.11; default 0.1)")
      ->check(CLI::PositiveNumber);
  sub->callback([args] { SetExitCodeOfLastCommand(RunSolveCommand(*args)); });
}

void RegisterEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalCommandArgs>();
  CLI::App* sub = app.add_subcommand("refplane", "score a reference-plane result against ground truth (docs/math.md §B.9)");
  SetCliExample(*sub, "rigrecon-eval refplane --result R.json --truth demo-out/groundtruth.json");
  sub->add_option("--result", args->result, "result JSON (rigrecon.refplane_result/1)")->required();
  sub->add_option("--truth", args->truth, "ground truth JSON (rigrecon.groundtruth/1): world_points, cameras")->required();
  sub->add_option("--json", args->json_out, "write the scores as JSON");
  sub->add_option("--alignment", args->alignment, "auto | projective (4x4) | similarity");
  sub->add_option("--max-rel", args->max_rel, "exit 1 when the max relative error exceeds this");
  sub->callback([args] { SetExitCodeOfLastCommand(RunEvalCommand(*args)); });
}

}  // namespace rigrecon::refplane
