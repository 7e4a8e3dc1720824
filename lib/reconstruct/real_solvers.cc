// The real solvers behind the solvers.h seam: lib/planar (Angst & Pollefeys) and lib/refplane (Rother &
// Carlsson). Each adapter only converts layouts; the solvers' statuses, diagnostics and timings are passed on.
// Their real-time settings come from the rig YAML (reconstruct.solver, config::RealtimeSolverConfig).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "linalg/linalg.h"
#include "reconstruct/service.h"

#include "planar/planar_refine.h"
#include "planar/planar_solver.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::reconstruct {
namespace {

class AngstPollefeysSolver : public PlanarSolver {
 public:
  explicit AngstPollefeysSolver(const config::RealtimeSolverConfig& rt) {
    options_.Check();
    // Real-time path: the closed form (or the warm start) is close enough that LM gets near the optimum in a
    // few steps; a relative cost change of 1e-6 (~5e-7 of the RMS) is below what the pixel noise resolves,
    // and from a warm start that is 2-3 iterations instead of 4-5 at 1e-10.
    refine_options_.max_iterations = rt.planar_max_iterations;
    refine_options_.function_tolerance = rt.planar_function_tolerance;
    refine_options_.parameter_tolerance = rt.planar_parameter_tolerance;
  }

  PlanarEstimate Solve(const io::Observations& obs, const PlanarSolveOptions& solve_options) override {
    // Layout: W^k is F x 2N_k, row f = frame utimes[f], column 2n + r = image row r of point n (MATH A.0).
    planar::PlanarMotionProblem problem;
    std::set<int64_t> times;
    for (const auto& f : obs.frames) times.insert(f.utime);
    problem.utimes.assign(times.begin(), times.end());
    for (const auto& cam : obs.cameras) {
      planar::PlanarCameraObservations c;
      c.id = cam.id;
      std::set<std::string> ids;
      for (const auto& f : obs.frames) {
        if (f.camera != cam.id) continue;
        for (const auto& [id, x] : f.points) ids.insert(id);
      }
      c.point_ids.assign(ids.begin(), ids.end());
      c.W = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(problem.utimes.size()),
                                      2 * static_cast<Eigen::Index>(c.point_ids.size()),
                                      std::numeric_limits<double>::quiet_NaN());
      for (const auto& f : obs.frames) {
        if (f.camera != cam.id) continue;
        const auto row = std::lower_bound(problem.utimes.begin(), problem.utimes.end(), f.utime) - problem.utimes.begin();
        for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
          auto it = f.points.find(c.point_ids[n]);
          if (it == f.points.end()) continue;
          c.W(row, 2 * static_cast<Eigen::Index>(n)) = it->second.x();
          c.W(row, 2 * static_cast<Eigen::Index>(n) + 1) = it->second.y();
        }
      }
      problem.cameras.push_back(std::move(c));
    }
    planar::PlanarMotionSolution sol;
    planar::PlanarMotionSummary sum;
    planar::SolvePlanarMotion(problem, options_, &sol, &sum);
    PlanarEstimate e;
    e.status = static_cast<int>(sum.status);
    e.status_name = planar::StatusName(sum.status);
    e.message = sum.message;
    for (const auto& a : sum.ambiguities) {
      e.ambiguities.push_back(std::string(planar::AmbiguityName(a.kind)) + (a.camera_id.empty() ? "" : ":" + a.camera_id));
    }
    e.singular_values = sum.singular_values;
    e.trig_conditioning = sum.trig_conditioning;
    e.rms_px = sum.rms_px;
    e.rms_closed_form_px = sum.rms_px;
    e.solve_time_ms = sum.total_ms;
    const double floor_px = std::max(std::sqrt(2.0) * sum.noise_sigma_px, 1e-6);
    // Warm start from the rig estimate (PlanarSolveOptions::initial) when the closed form is OK or only
    // ill-conditioned (a structurally degenerate window -- straight-line motion, rank deficiency -- keeps its
    // status: the rig estimate would only hide that the window itself determines nothing).
    const bool warm_allowed = sum.IsOk() || sum.status == planar::PlanarMotionStatus::kTrigIllConditioned;
    const auto refine_t0 = std::chrono::steady_clock::now();
    // Refinement options with what is left of the window's budget (live), at least 1 ms.
    auto budgeted = [&] {
      planar::PlanarRefineOptions o = refine_options_;
      if (solve_options.refine_budget_ms > 0) {
        const double used =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - refine_t0).count();
        o.max_time_ms = std::max(1.0, solve_options.refine_budget_ms - used);
      }
      return o;
    };
    if (solve_options.refine && solve_options.initial && warm_allowed) {
      planar::PlanarMotionSolution warm;
      planar::PlanarRefineSummary ws;
      if (WarmStart(problem, *solve_options.initial, &warm) &&
          planar::RefinePlanarMotion(problem, budgeted(), &warm, &ws) && ws.success) {
        e.solve_time_ms += ws.time_ms;
        const double closed_rms = sum.IsOk() ? sum.rms_px : std::numeric_limits<double>::infinity();
        if (ws.final_rms_px <= options_.max_rms_to_noise * floor_px && ws.final_rms_px <= closed_rms) {
          if (!sum.IsOk()) {
            e.status = 0;
            e.status_name = "OK";
            e.message = "closed form ill-conditioned (" + sum.message + "); refined from the rig estimate to the noise floor";
          } else {
            e.message = "refined from the rig estimate";
          }
          e.rms_px = ws.final_rms_px;
          return Fill(std::move(e), warm);
        }
      }
    }
    // A closed form judged not determined at this noise level (kTrigIllConditioned) still carries a solution;
    // like MakePlanarResult, accept it only when the refinement started from it reaches the noise floor.
    const bool rescue = !sum.IsOk() && sum.status == planar::PlanarMotionStatus::kTrigIllConditioned &&
                        sum.has_solution && solve_options.refine;
    if (!sum.IsOk() && !rescue) return e;
    // MATH C.1: for smooth motion the closed form is far from the noise floor; Levenberg-Marquardt started from
    // it reaches it. A refinement that fails keeps the closed form (its RMS is what is published).
    if (solve_options.refine) {
      planar::PlanarRefineSummary rs;
      planar::PlanarMotionSolution refined = sol;
      if (planar::RefinePlanarMotion(problem, budgeted(), &refined, &rs) && rs.success &&
          rs.final_rms_px <= rs.initial_rms_px) {
        sol = std::move(refined);
        e.rms_px = rs.final_rms_px;
        e.rms_closed_form_px = rs.initial_rms_px;
      }
      e.solve_time_ms += rs.time_ms;
    }
    if (rescue) {
      if (!(e.rms_px <= options_.max_rms_to_noise * floor_px)) return e;  // still the closed form's status
      e.status = 0;
      e.status_name = "OK";
      e.message = "closed form ill-conditioned (" + sum.message + "); refinement reached the noise floor";
    }
    return Fill(std::move(e), sol);
  }

 private:
  // The solution's motion and cameras into the estimate.
  static PlanarEstimate Fill(PlanarEstimate e, const planar::PlanarMotionSolution& sol) {
    e.axis = sol.axis;
    e.plane_basis = sol.plane_basis;
    e.utimes = sol.utimes;
    for (Eigen::Index f = 0; f < sol.angle.size(); ++f) {
      e.angles.push_back(sol.angle(f));
      e.t.emplace_back(sol.t.col(f));
    }
    for (const auto& c : sol.cameras) {
      PlanarCamera pc;
      pc.id = c.id;
      pc.P = c.P;
      pc.rho = c.rho;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) pc.points[c.point_ids[n]] = c.points.col(static_cast<Eigen::Index>(n));
      e.cameras.push_back(std::move(pc));
    }
    return e;
  }

  // The rig estimate as a starting point in the problem's layout: every camera and every one of its points
  // must be in the rig estimate, and every frame must have a pose. Poses, cameras and points are in the rig
  // (axis) frame, so the refined window comes out in it.
  static bool WarmStart(const planar::PlanarMotionProblem& problem, const PlanarEstimate& rig,
                        planar::PlanarMotionSolution* out) {
    out->utimes = problem.utimes;
    const auto F = static_cast<Eigen::Index>(problem.utimes.size());
    out->angle.resize(F);
    out->t.resize(2, F);
    std::map<int64_t, std::size_t> frame;
    for (std::size_t f = 0; f < rig.utimes.size() && f < rig.angles.size() && f < rig.t.size(); ++f) frame[rig.utimes[f]] = f;
    for (Eigen::Index f = 0; f < F; ++f) {
      auto it = frame.find(problem.utimes[static_cast<std::size_t>(f)]);
      if (it == frame.end()) return false;
      out->angle(f) = rig.angles[it->second];
      out->t.col(f) = rig.t[it->second];
    }
    out->axis = rig.axis;
    out->plane_basis = rig.plane_basis;
    out->cameras.clear();
    for (const auto& c : problem.cameras) {
      const PlanarCamera* rc = rig.FindCamera(c.id);
      if (rc == nullptr || !(rc->rho > 0)) return false;
      planar::PlanarCameraSolution cs;
      cs.id = c.id;
      cs.P = rc->P;
      cs.rho = rc->rho;
      cs.point_ids = c.point_ids;
      cs.points.resize(3, static_cast<Eigen::Index>(c.point_ids.size()));
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
        auto p = rc->points.find(c.point_ids[n]);
        if (p != rc->points.end()) {
          cs.points.col(static_cast<Eigen::Index>(n)) = p->second;
          continue;
        }
        // A point the rig estimate does not have yet (e.g. a tag that just came into view): triangulated from
        // the window with the rig's camera and the frames' poses, x_f = C (R(alpha_f) s + (t_f, 0)) + b is
        // linear in s (2F equations, 3 unknowns).
        const Eigen::Index Fi = static_cast<Eigen::Index>(F);
        Eigen::MatrixXd A(2 * Fi, 3);
        Eigen::VectorXd y(2 * Fi);
        const Eigen::Matrix<double, 2, 3> C = rc->P.leftCols<3>();
        for (Eigen::Index f = 0; f < Fi; ++f) {
          const double ca = std::cos(out->angle(f)), sa = std::sin(out->angle(f));
          Eigen::Matrix3d R;
          R << ca, -sa, 0, sa, ca, 0, 0, 0, 1;
          A.middleRows<2>(2 * f) = C * R;
          const Eigen::Vector2d x(c.W(f, static_cast<Eigen::Index>(2 * n)), c.W(f, static_cast<Eigen::Index>(2 * n + 1)));
          y.segment<2>(2 * f) = x - C.leftCols<2>() * out->t.col(f) - rc->P.col(3);
        }
        const Eigen::Vector3d sn = linalg::SolveLeastSquares(A, y);
        if (!sn.allFinite()) return false;
        cs.points.col(static_cast<Eigen::Index>(n)) = sn;
      }
      out->cameras.push_back(std::move(cs));
    }
    return true;
  }

  planar::PlanarMotionOptions options_;
  planar::PlanarRefineOptions refine_options_;
};

class RotherCarlssonSolver : public RefplaneSolver {
 public:
  explicit RotherCarlssonSolver(const config::RealtimeSolverConfig& rt) : solver_(RealTimeOptions(rt)) {}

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
  s.planar = std::make_unique<AngstPollefeysSolver>(rig.reconstruct.solver);
  if (rig.tags.reference_id) s.refplane = std::make_unique<RotherCarlssonSolver>(rig.reconstruct.solver);
  return s;
}

}  // namespace rigrecon::reconstruct
