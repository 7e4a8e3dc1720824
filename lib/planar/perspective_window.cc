#include "planar/perspective_window.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <Eigen/Dense>

#include "linalg/linalg.h"

namespace rigrecon::planar {
namespace {

// Mean depth X_c[2] of camera k's points over the frames (rig units).
double MeanDepth(const PerspectivePlanarSolution& s, std::size_t k) {
  const PerspectiveCameraSolution& c = s.cameras[k];
  const Eigen::Matrix3d R = c.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d tc = c.T_camera_rig.topRightCorner<3, 1>();
  double sum = 0.0;
  Eigen::Index count = 0;
  for (Eigen::Index f = 0; f < s.angle.size(); ++f) {
    const Eigen::Matrix3d Rf = RotationAboutZ(s.angle[f]);
    const Eigen::Vector3d tf(s.t(0, f), s.t(1, f), 0.0);
    for (Eigen::Index n = 0; n < c.points.cols(); ++n) {
      sum += (R * (Rf * c.points.col(n) + tf) + tc).z();
      ++count;
    }
  }
  return count > 0 ? sum / static_cast<double>(count) : 1.0;
}

// A point the warm start lacks (a tag that just came into view): with the frames' poses and the camera known,
// [x; 1] x (A_f s + b_f) = 0 for the undistorted normalised image x of frame f (A_f = R Rz(alpha_f),
// b_f = R (t_f, 0) + t_c) is linear in s: 2F equations, 3 unknowns.
bool TriangulatePoint(const PerspectivePlanarSolution& s, const PerspectiveCameraSolution& c,
                      const camera::Undistorter& undistorter, const Eigen::MatrixXd& W, Eigen::Index n,
                      Eigen::Vector3d* point) {
  const Eigen::Index F = s.angle.size();
  const Eigen::Matrix3d R = c.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d tc = c.T_camera_rig.topRightCorner<3, 1>();
  Eigen::MatrixXd A(2 * F, 3);
  Eigen::VectorXd y(2 * F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const camera::UnprojectResult un = undistorter.Unproject(Eigen::Vector2d(W(f, 2 * n), W(f, 2 * n + 1)));
    if (!un.ok()) return false;
    const Eigen::Matrix3d Af = R * RotationAboutZ(s.angle[f]);
    const Eigen::Vector3d bf = R * Eigen::Vector3d(s.t(0, f), s.t(1, f), 0.0) + tc;
    A.row(2 * f) = Af.row(0) - un.xy.x() * Af.row(2);
    A.row(2 * f + 1) = Af.row(1) - un.xy.y() * Af.row(2);
    y(2 * f) = un.xy.x() * bf.z() - bf.x();
    y(2 * f + 1) = un.xy.y() * bf.z() - bf.y();
  }
  *point = linalg::SolveLeastSquares(A, y);
  return point->allFinite();
}

// The warm start in the problem's layout: every camera perspective, every frame posed; missing points triangulated.
bool PerspectiveWarmStart(const PerspectivePlanarProblem& problem, const PlanarMotionSolution& initial,
                          PerspectivePlanarSolution* out) {
  const PlanarMotionProblem& obs = problem.observations;
  const auto F = static_cast<Eigen::Index>(obs.utimes.size());
  std::map<int64_t, Eigen::Index> frame;
  for (std::size_t f = 0; f < initial.utimes.size(); ++f)
    if (static_cast<Eigen::Index>(f) < initial.angle.size() && static_cast<Eigen::Index>(f) < initial.t.cols())
      frame[initial.utimes[f]] = static_cast<Eigen::Index>(f);
  out->utimes = obs.utimes;
  out->angle.resize(F);
  out->t.resize(2, F);
  for (Eigen::Index f = 0; f < F; ++f) {
    const auto it = frame.find(obs.utimes[static_cast<std::size_t>(f)]);
    if (it == frame.end()) return false;
    out->angle(f) = initial.angle(it->second);
    out->t.col(f) = initial.t.col(it->second);
  }
  out->cameras.clear();
  for (std::size_t k = 0; k < obs.cameras.size(); ++k) {
    const PlanarCameraObservations& co = obs.cameras[k];
    const PlanarCameraSolution* ic = initial.FindCamera(co.id);
    if (ic == nullptr || !ic->perspective) return false;
    PerspectiveCameraSolution c;
    c.id = co.id;
    c.T_camera_rig = ic->perspective->T_camera_rig;
    c.point_ids = co.point_ids;
    c.points.resize(3, static_cast<Eigen::Index>(co.point_ids.size()));
    std::optional<camera::Undistorter> undistorter;
    for (std::size_t n = 0; n < co.point_ids.size(); ++n) {
      const auto ni = static_cast<Eigen::Index>(n);
      if (const std::optional<Eigen::Vector3d> p = ic->FindPoint(co.point_ids[n])) {
        c.points.col(ni) = *p;
        continue;
      }
      if (!undistorter) undistorter.emplace(problem.intrinsics[k]);
      Eigen::Vector3d p;
      if (!TriangulatePoint(*out, c, *undistorter, co.W, ni, &p)) return false;
      c.points.col(ni) = p;
    }
    out->cameras.push_back(std::move(c));
  }
  return true;
}

PlanarResult PerspectiveFailure(PlanarMotionStatus status, const std::string& message, const PlanarMotionProblem& p) {
  PlanarResult r = FailedPlanarResult(status, message);
  r.model = PlanarCameraModel::kPerspective;
  r.closed_form.num_frames = static_cast<int>(p.utimes.size());
  r.closed_form.num_cameras = static_cast<int>(p.cameras.size());
  for (const auto& c : p.cameras) r.closed_form.num_points += static_cast<int>(c.point_ids.size());
  return r;
}

}  // namespace

void PerspectiveAffineApproximation(double depth, PlanarCameraSolution* camera) {
  const PlanarPerspectiveCamera& pc = *camera->perspective;
  const Eigen::Matrix3d R = pc.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d tc = pc.T_camera_rig.topRightCorner<3, 1>();
  const Eigen::Vector3d centre = -R.transpose() * tc;
  const Eigen::Vector3d X0 = centre + depth * R.row(2).transpose();  // rig frame, on the optical axis
  Eigen::Matrix<double, 2, 3> J;
  const Eigen::Vector2d u0 = pc.intrinsics.Project(R * X0 + tc, &J);
  const Eigen::Matrix<double, 2, 3> C = J * R;
  camera->P.leftCols<3>() = C;
  camera->P.col(3) = u0 - C * X0;
  camera->rho = std::sqrt(0.5 * C.squaredNorm());
}

bool ToPerspectiveSolution(const PlanarMotionSolution& s, PerspectivePlanarSolution* out,
                           std::vector<camera::CameraModel>* intrinsics) {
  const auto F = static_cast<Eigen::Index>(s.utimes.size());
  if (s.angle.size() != F || s.t.cols() != F) return false;
  out->utimes = s.utimes;
  out->angle = s.angle;
  out->t = s.t;
  out->axis = s.axis;
  out->plane_basis = s.plane_basis;
  out->cameras.clear();
  intrinsics->clear();
  for (const auto& c : s.cameras) {
    if (!c.perspective) return false;
    PerspectiveCameraSolution pc;
    pc.id = c.id;
    pc.T_camera_rig = c.perspective->T_camera_rig;
    pc.point_ids = c.point_ids;
    pc.points = c.points;
    out->cameras.push_back(std::move(pc));
    intrinsics->push_back(c.perspective->intrinsics);
  }
  return true;
}

PlanarMotionSolution FromPerspectiveSolution(const PerspectivePlanarSolution& p,
                                             const std::vector<camera::CameraModel>& intrinsics) {
  PlanarMotionSolution s;
  s.utimes = p.utimes;
  s.angle = p.angle;
  s.t = p.t;
  s.axis = p.axis;
  s.plane_basis = p.plane_basis;
  for (std::size_t k = 0; k < p.cameras.size(); ++k) {
    const PerspectiveCameraSolution& pc = p.cameras[k];
    PlanarCameraSolution c;
    c.id = pc.id;
    c.point_ids = pc.point_ids;
    c.points = pc.points;
    c.perspective = PlanarPerspectiveCamera{k < intrinsics.size() ? intrinsics[k] : camera::CameraModel(),
                                            pc.T_camera_rig};
    PerspectiveAffineApproximation(std::max(MeanDepth(p, k), 1e-9), &c);
    s.cameras.push_back(std::move(c));
  }
  return s;
}

PlanarResult SolvePerspectiveWindow(const PlanarMotionProblem& problem, const PlanarPipelineOptions& options) {
  PerspectivePlanarProblem pp;
  pp.observations = problem;
  pp.tag_size = options.tag_size;
  for (const auto& c : problem.cameras) {
    const auto it = options.intrinsics.find(c.id);
    if (it == options.intrinsics.end())
      return PerspectiveFailure(PlanarMotionStatus::kInvalidInput,
                                "perspective model: camera '" + c.id + "' has no intrinsics (K)", problem);
    pp.intrinsics.push_back(it->second);
  }
  auto finish = [&](PlanarResult r, const PerspectivePlanarSolution& sol, const std::vector<PlanarAmbiguityEntry>& amb) {
    r.model = PlanarCameraModel::kPerspective;
    r.units = sol.units;
    r.ambiguities = amb;
    r.solution = FromPerspectiveSolution(sol, pp.intrinsics);
    r.solution.utimes = problem.utimes;
    return r;
  };
  std::vector<PlanarAmbiguityEntry> ambiguities;
  if (problem.cameras.size() >= 2) ambiguities.push_back({PlanarAmbiguity::kAxisTranslationPerCamera, ""});

  // Warm start (live): one bundle adjustment from the rig estimate, accepted at a small RMS and when the motion is
  // not degenerate in the perspective model.
  double warm_ms = 0.0;
  std::optional<PerspectiveRefineReport> warm_report;
  if (options.refine && options.initial) {
    PerspectivePlanarSolution warm;
    if (PerspectiveWarmStart(pp, *options.initial, &warm) && MinimumDepth(warm) > 0.0) {
      // From a close start: the refinement's settings (the service's real-time ones: a few iterations, stopped at
      // a relative cost change below what the pixel noise resolves) and the window's wall-clock budget.
      PerspectivePlanarOptions wo = options.perspective;
      wo.function_tolerance = options.refinement.function_tolerance;
      wo.parameter_tolerance = options.refinement.parameter_tolerance;
      if (options.time_budget_ms > 0) wo.max_time_ms = options.time_budget_ms;
      PerspectiveRefineReport rep;
      const bool refined = RefinePerspectivePlanarMotion(pp, wo, options.refinement.max_iterations, &warm, &rep);
      if (refined) ApplyPerspectiveGauge(pp.tag_size, &warm);  // units: metres from the tags
      warm_ms = rep.time_ms;
      warm_report = rep;
      PlanarMotionStatus status = PlanarMotionStatus::kOk;
      std::string message;
      if (refined && rep.final_rms_px <= options.perspective_max_warm_rms_px && MinimumDepth(warm) > 0.0 &&
          JudgePerspectiveMotion(warm, options.perspective, &status, &message)) {
        PlanarResult r;
        r.status = PlanarMotionStatus::kOk;
        r.message = "refined from the rig estimate";
        r.rms_px = rep.final_rms_px;
        r.rms_closed_form_px = rep.initial_rms_px;
        r.solve_time_ms = rep.time_ms;
        r.refined_from = PlanarRefinedFrom::kWarmStart;
        r.perspective_warm = rep;
        r.closed_form.status = PlanarMotionStatus::kOk;
        r.closed_form.num_frames = static_cast<int>(problem.utimes.size());
        r.closed_form.num_cameras = static_cast<int>(problem.cameras.size());
        for (const auto& c : problem.cameras) r.closed_form.num_points += static_cast<int>(c.point_ids.size());
        return finish(std::move(r), warm, ambiguities);
      }
    }
  }

  // Cold: multi-start initialisation and bundle adjustment (perspective_solver.h).
  PerspectivePlanarSolution sol;
  PerspectivePlanarSummary sum;
  const bool ok = SolvePerspectivePlanarMotion(pp, options.perspective, &sol, &sum);
  PlanarResult r = PerspectiveFailure(sum.status, sum.message, problem);
  r.perspective = sum;
  r.perspective_warm = warm_report;
  r.solve_time_ms = sum.total_ms + warm_ms;
  r.rms_closed_form_px = sum.affine_rms_px;
  if (!ok) {
    r.ambiguities = sum.ambiguities;
    return r;
  }
  r.rms_px = sum.rms_px;
  r.refined_from = PlanarRefinedFrom::kClosedForm;
  return finish(std::move(r), sol, sum.ambiguities);
}

}  // namespace rigrecon::planar
