// The real solvers behind the solvers.h seam: lib/planar (Angst & Pollefeys) and lib/refplane (Rother &
// Carlsson). The planar adapter only converts layouts; the reference-plane one also runs the metric path of
// docs/math.md §B.14 on calibrated rigs. The solvers' statuses, diagnostics and timings are passed on.
// The reference-plane solver's real-time settings come from the rig YAML (reconstruct.solver); the planar ones
// travel with every window in planar::PlanarPipelineOptions (Reconstructor::PreparePlanar).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "linalg/linalg.h"
#include "reconstruct/service.h"

#include "planar/planar_pipeline.h"
#include "refplane/refplane_metric_frame.h"
#include "refplane/refplane_reference.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_weighting.h"

namespace rigrecon::reconstruct {
namespace {

// lib/planar's pipeline on the window's observations (observations -> problem in lib/planar too).
class AngstPollefeysSolver : public PlanarWindowSolver {
 public:
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override {
    const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(obs);
    if (!build.ok) return planar::FailedPlanarResult(planar::PlanarMotionStatus::kNoObservations, build.message);
    planar::PlanarResult r = planar::SolvePlanarWindow(build.problem, options);
    planar::AttachProblemBuild(build, &r);
    return r;
  }
};

// Projective on the raw pixels for an uncalibrated rig. When the rig YAML gives every camera of the view set its
// intrinsics (config::CameraConfig::model), the metric path of docs/math.md §B.14: corners undistorted with
// their covariance into the rows of S (§B.13), each view's rotation from the reference tag's square of side
// tags.world_tag_size (§B.12), the metric linear solve, the refinement through the lens, the result put into the
// reference tag's plane frame in metres and checked for plausibility. Nothing here throws (the options are checked
// in the constructor, at configuration time).
class RotherCarlssonSolver : public RefplaneWindowSolver {
 public:
  explicit RotherCarlssonSolver(const config::RigConfig& rig)
      : solver_(RealTimeOptions(rig.reconstruct.solver)),
        geometry_(refplane::SquareReference(rig.tags.world_tag_size > 0 ? rig.tags.world_tag_size : 1.0)),
        units_(rig.tags.world_tag_size > 0 ? "m" : "arbitrary"),
        metric_solver_(MetricOptions(rig.reconstruct.solver, geometry_)) {
    for (const auto& c : rig.cameras)
      if (c.model) lenses_[c.id] = *c.model;
    weighting_.Check();
    refine_.max_iterations = 50;  // a few ms for the service's 4-8 views; NOT_CONVERGED is published as such
    refine_.Check();
  }

  refplane::RefPlaneResult Solve(const io::Observations& obs, const std::vector<std::string>& reference) override {
    std::vector<refplane::View> views;
    bool calibrated = !obs.frames.empty();
    for (const auto& f : obs.frames) {
      refplane::View v;
      v.camera = f.camera;
      v.utime = f.utime;
      v.points = f.points;
      calibrated = calibrated && lenses_.count(f.camera) > 0;
      views.push_back(std::move(v));
    }
    std::array<std::string, 4> ref;
    for (std::size_t i = 0; i < 4 && i < reference.size(); ++i) ref[i] = reference[i];
    if (!calibrated) return solver_.Solve(views, ref);
    return SolveMetric(views, ref);
  }

 private:
  refplane::RefPlaneResult SolveMetric(const std::vector<refplane::View>& raw, const std::array<std::string, 4>& ref) {
    const auto wall0 = std::chrono::steady_clock::now();
    refplane::LensWeightingSummary lens;
    std::vector<refplane::View> views = refplane::UndistortViews(raw, lenses_, weighting_, &lens);
    const refplane::ReferenceCalibration cal =
        refplane::CalibrateFromReference(&views, ref, geometry_, kReferenceTolerancePx);
    if (!cal.ok) {
      // The images contradict the reference square with these intrinsics: the rig is treated as uncalibrated.
      refplane::RefPlaneResult r = solver_.Solve(raw, ref);
      r.message = "metric mode refused (" + cal.message + "), projective on raw pixels" +
                  (r.message.empty() ? "" : "; " + r.message);
      return r;
    }
    refplane::RefPlaneResult r = metric_solver_.Solve(views, ref);
    const std::array<Eigen::Vector3d, 4> world = refplane::ReferenceWorldPoints(geometry_);
    if (r.frame_kind == refplane::FrameKind::kMetric && !r.points.empty()) {
      // The reference tag's plane frame, then the refinement with its corners held on the known square (the ML
      // estimate given the tag's geometry, §B.14), whatever the linear status.
      if (refplane::RegaugeToReference(world, &r)) {
        r.units = units_;
        refplane::RefineOptions fixed = refine_;
        if (refplane::SnapToReference(world, &r)) fixed.fixed_points.assign(ref.begin(), ref.end());
        if (refplane::IsRefinable(r)) refplane::RefineRefPlane(views, &r, fixed);
      } else if (r.ok()) {
        r.status = refplane::Status::kDegenerateReference;
        r.message = "the reconstructed reference tag corners do not fix the metric frame";
      }
      refplane::DemoteImplausible(views, world, &r);
    }
    if (!lens.dropped.empty())
      r.message += (r.message.empty() ? "" : "; ") + std::to_string(lens.dropped.size()) +
                   " corner(s) outside the lens model's valid region dropped, e.g. " + lens.dropped.front();
    r.timings.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
    return r;
  }

  // Real-time settings (defaults in config::RealtimeSolverConfig): the service's views are the rig's few
  // static cameras and every point it passes is seen by at least two of them, so the visibility pre-check (one
  // more SVD of S) is skipped; near-plane points are excluded by threshold instead of the iterative search (one
  // solve instead of up to n/2), and the reprojection re-weighting stops after 2 re-solves. Measured: the
  // library defaults made live latency p99 8.8 s.
  static refplane::RefPlaneOptions RealTimeOptions(const config::RealtimeSolverConfig& rt) {
    refplane::RefPlaneOptions o;
    o.check_visibility = rt.refplane_check_visibility;
    o.near_plane = NearPlaneModeOf(rt.refplane_near_plane);
    o.near_plane_threshold = rt.refplane_near_plane_threshold;
    o.reweight_max_iterations = rt.refplane_reweight_max_iterations;
    o.Check();
    return o;
  }
  // Metric: the reference tag's square as the gauge (§B.12) and near-plane points triangulated finite (§B.13:
  // the refinement from Eq 17's W = 0 start can stop in a local minimum).
  static refplane::RefPlaneOptions MetricOptions(const config::RealtimeSolverConfig& rt,
                                                 const refplane::ReferenceGeometry& geometry) {
    refplane::RefPlaneOptions o = RealTimeOptions(rt);
    o.metric = true;
    o.reference_world = refplane::ReferenceWorldPoints(geometry);
    o.metric_reference_side = (geometry[1] - geometry[0]).norm();
    o.off_plane = refplane::OffPlaneReconstruction::kTriangulate;
    o.Check();
    return o;
  }
  static refplane::NearPlaneMode NearPlaneModeOf(const std::string& name) {
    if (name == "none") return refplane::NearPlaneMode::kNone;
    if (name == "iterative") return refplane::NearPlaneMode::kIterative;
    if (name == "fixed_count") return refplane::NearPlaneMode::kFixedCount;
    return refplane::NearPlaneMode::kThreshold;  // config::RealtimeSolverConfig::Check allows only these four
  }
  // Median RMS px of the declared square at its best pose above which the images contradict it (§B.12).
  static constexpr double kReferenceTolerancePx = 2.0;

  refplane::RefPlaneSolver solver_;
  refplane::ReferenceGeometry geometry_;
  std::string units_;
  refplane::RefPlaneSolver metric_solver_;
  std::map<std::string, camera::CameraModel> lenses_;
  refplane::LensWeightingOptions weighting_;
  refplane::RefineOptions refine_;
};

}  // namespace

SolverSet MakeSolvers(const config::RigConfig& rig) {
  SolverSet s;
  s.planar = std::make_unique<AngstPollefeysSolver>();
  if (rig.tags.reference_id) s.refplane = std::make_unique<RotherCarlssonSolver>(rig);
  return s;
}

}  // namespace rigrecon::reconstruct
