// The real solvers behind the solvers.h seam: lib/planar (Angst & Pollefeys) and lib/refplane (Rother &
// Carlsson). Each adapter only converts layouts; the solvers' statuses, diagnostics and timings are passed on.
// The refplane half is built with RIGRECON_HAVE_REFPLANE when lib/refplane is in the tree.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "linalg/linalg.h"
#include "reconstruct/service.h"

#include "planar/planar_pipeline.h"
#if RIGRECON_HAVE_REFPLANE
#include "refplane/refplane_solver.h"
#endif

namespace rigrecon::reconstruct {
namespace {

// lib/planar's pipeline on the window's observations (observations -> problem in lib/planar too).
class AngstPollefeysSolver : public PlanarSolver {
 public:
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override {
    const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(obs);
    if (!build.ok) return planar::FailedPlanarResult(planar::PlanarMotionStatus::kNoObservations, build.message);
    planar::PlanarResult r = planar::SolvePlanarWindow(build.problem, options);
    planar::AttachProblemBuild(build, &r);
    return r;
  }
};

#if RIGRECON_HAVE_REFPLANE
class RotherCarlssonSolver : public RefplaneSolver {
 public:
  RefplaneEstimate Solve(const io::Observations& obs, const std::vector<std::string>& reference) override {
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
    const refplane::RefPlaneResult r = solver_.Solve(views, ref);
    RefplaneEstimate e;
    e.status = static_cast<int>(r.status);
    e.status_name = r.status_name();
    e.message = r.message;
    e.frame_kind = refplane::FrameKindName(r.frame_kind);
    e.points = r.points;
    for (const auto& [id, x] : r.plane_points) e.points.emplace(id, x);  // (x, y, w): the finite representative
    for (const auto& v : r.views) e.views.push_back({v.camera, v.utime, v.center, v.P});
    e.singular_value_ratio = r.singular_value_ratio;
    e.rms_px = r.rms_px;
    e.excluded_points = r.excluded_points;
    e.solve_time_ms = r.timings.total_ms;
    return e;
  }

 private:
  // Real-time settings: the service's views are the rig's few static cameras and every point it passes is
  // seen by at least two of them, so the visibility pre-check (one more SVD of S) is skipped; near-plane points
  // are excluded by threshold instead of the iterative search (one solve instead of up to n/2), and the
  // reprojection re-weighting stops after 2 re-solves. Measured: the defaults made live latency p99 8.8 s.
  static refplane::RefPlaneOptions RealTimeOptions() {
    refplane::RefPlaneOptions o;
    o.check_visibility = false;
    o.near_plane = refplane::NearPlaneMode::kThreshold;
    o.reweight_max_iterations = 2;
    return o;
  }
  refplane::RefPlaneSolver solver_{RealTimeOptions()};
};
#endif

}  // namespace

SolverSet MakeSolvers(const config::RigConfig& rig) {
  SolverSet s;
  s.planar = std::make_unique<AngstPollefeysSolver>();
#if RIGRECON_HAVE_REFPLANE
  if (rig.tags.reference_id) s.refplane = std::make_unique<RotherCarlssonSolver>();
#else
  (void)rig;
#endif
  return s;
}

}  // namespace rigrecon::reconstruct
