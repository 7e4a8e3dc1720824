// The real solvers behind the solvers.h seam: lib/planar (Angst & Pollefeys) and lib/refplane (Rother &
// Carlsson). Each adapter only converts layouts; the solvers' statuses, diagnostics and timings are passed on.
// The reference-plane solver's real-time settings come from the rig YAML (reconstruct.solver); the planar ones
// travel with every window in planar::PlanarPipelineOptions (Reconstructor::PreparePlanar).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "linalg/linalg.h"
#include "reconstruct/service.h"

#include "planar/planar_pipeline.h"
#include "refplane/refplane_solver.h"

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

class RotherCarlssonSolver : public RefplaneWindowSolver {
 public:
  explicit RotherCarlssonSolver(const config::RealtimeSolverConfig& rt) : solver_(RealTimeOptions(rt)) {}

  refplane::RefPlaneResult Solve(const io::Observations& obs, const std::vector<std::string>& reference) override {
    std::vector<refplane::View> views;
    for (const auto& f : obs.frames) {
      refplane::View v;
      v.camera = f.camera;
      v.utime = f.utime;
      v.points = f.points;
      views.push_back(std::move(v));
    }
    std::array<std::string, 4> ref;
    for (std::size_t i = 0; i < 4 && i < reference.size(); ++i) ref[i] = reference[i];
    return solver_.Solve(views, ref);
  }

 private:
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
  static refplane::NearPlaneMode NearPlaneModeOf(const std::string& name) {
    if (name == "none") return refplane::NearPlaneMode::kNone;
    if (name == "iterative") return refplane::NearPlaneMode::kIterative;
    if (name == "fixed_count") return refplane::NearPlaneMode::kFixedCount;
    return refplane::NearPlaneMode::kThreshold;  // config::RealtimeSolverConfig::Check allows only these four
  }
  refplane::RefPlaneSolver solver_;
};

}  // namespace

SolverSet MakeSolvers(const config::RigConfig& rig) {
  SolverSet s;
  s.planar = std::make_unique<AngstPollefeysSolver>();
  if (rig.tags.reference_id) s.refplane = std::make_unique<RotherCarlssonSolver>(rig.reconstruct.solver);
  return s;
}

}  // namespace rigrecon::reconstruct
