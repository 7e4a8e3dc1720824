#include "planar/planar_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "common/check.h"
#include "linalg/linalg.h"
#include "planar/perspective_window.h"

namespace rigrecon::planar {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

PlanarResult FromClosedForm(const PlanarMotionSummary& summary) {
  PlanarResult r;
  r.status = summary.status;
  r.message = summary.message;
  r.ambiguities = summary.ambiguities;
  r.rms_px = summary.rms_px;
  r.rms_closed_form_px = summary.rms_px;
  r.singular_values = summary.singular_values;
  r.trig_conditioning = summary.trig_conditioning;
  r.solve_time_ms = summary.total_ms;
  r.closed_form = summary;
  return r;
}

}  // namespace

PlanarCameraModel ChooseCameraModel(const std::string& requested, const io::Observations& obs) {
  std::set<std::string> with_frames;
  for (const auto& f : obs.frames) with_frames.insert(f.camera);
  std::string without_k;
  for (const auto& c : obs.cameras)
    if (with_frames.count(c.id) && !c.K && without_k.empty()) without_k = c.id;
  if (requested == "auto") return without_k.empty() ? PlanarCameraModel::kPerspective : PlanarCameraModel::kAffine;
  const std::optional<PlanarCameraModel> m = CameraModelFromName(requested);
  if (!m) throw InputError("--model: '" + requested + "' is not one of perspective, affine, auto");
  if (*m == PlanarCameraModel::kPerspective && !without_k.empty())
    throw InputError("--model perspective: camera '" + without_k + "' has no K (intrinsics) in the observations");
  return *m;
}

std::map<std::string, camera::CameraModel> IntrinsicsOf(const io::Observations& obs) {
  std::map<std::string, camera::CameraModel> out;
  for (const auto& c : obs.cameras)
    if (const std::optional<camera::CameraModel> m = c.Model()) out[c.id] = *m;
  return out;
}

void PlanarPipelineOptions::Check() const {
  if (!CameraModelFromName(CameraModelName(camera_model)))
    throw InputError("PlanarPipelineOptions: unknown camera_model");
  if (camera_model == PlanarCameraModel::kPerspective) {
    perspective.Check();
    for (const auto& [id, m] : intrinsics) {
      const std::string why = m.Validate();
      if (!why.empty()) throw InputError("PlanarPipelineOptions: intrinsics of camera '" + id + "': " + why);
    }
    if (!(tag_size >= 0.0) || !std::isfinite(tag_size)) throw InputError("PlanarPipelineOptions: tag_size must be >= 0");
    if (!(perspective_max_warm_rms_px > 0.0) || !std::isfinite(perspective_max_warm_rms_px))
      throw InputError("PlanarPipelineOptions: perspective_max_warm_rms_px must be > 0");
  }
  motion.Check();
  refinement.Check();
  if (!(time_budget_ms >= 0.0) || !std::isfinite(time_budget_ms))
    throw InputError("PlanarPipelineOptions: time_budget_ms must be >= 0");
  if (initial && (initial->axis - Eigen::Vector3d::UnitZ()).norm() > 1e-12)
    throw InputError("PlanarPipelineOptions: the warm start must be in an axis frame (axis e3)");
}

PlanarPipelineOptions RealTimePipelineOptions() {
  PlanarPipelineOptions o;
  o.refine = true;
  o.refinement.max_iterations = 10;
  o.refinement.function_tolerance = 1e-6;
  o.refinement.parameter_tolerance = 1e-8;
  return o;
}

std::string PlanarResult::BriefReport() const {
  std::ostringstream os;
  os << "planar: " << StatusName(status) << ", F=" << closed_form.num_frames << " K=" << closed_form.num_cameras
     << " N=" << closed_form.num_points;
  if (num_points_given > 0)
    os << " (observations: " << num_points_used << " of " << num_points_given << " points, " << num_frames_used
       << " of " << num_frames_given << " frames used)";
  os << ", RMS " << rms_px << " px (closed form " << rms_closed_form_px
     << " px)";
  if (refined_from == PlanarRefinedFrom::kWarmStart) os << ", refined from the warm start";
  if (refined_from == PlanarRefinedFrom::kClosedForm) os << ", refined";
  os << ", " << solve_time_ms << " ms";
  if (!message.empty()) os << ": " << message;
  return os.str();
}

PlanarResult FailedPlanarResult(PlanarMotionStatus status, std::string message) {
  PlanarResult r;
  r.status = status;
  r.message = std::move(message);
  r.closed_form.status = status;
  r.closed_form.message = r.message;
  return r;
}

PlanarResult SolvePlanarWindow(const PlanarMotionProblem& problem, const PlanarPipelineOptions& options) {
  if (options.camera_model == PlanarCameraModel::kPerspective) return SolvePerspectiveWindow(problem, options);
  PlanarMotionSolution closed;
  PlanarMotionSummary summary;
  SolvePlanarMotion(problem, options.motion, &closed, &summary);
  PlanarResult r = FromClosedForm(summary);
  const bool poor_start = summary.status == PlanarMotionStatus::kTrigIllConditioned && summary.has_solution;
  if (!options.refine || !(summary.ok() || summary.status == PlanarMotionStatus::kTrigIllConditioned)) {
    if (summary.ok()) r.solution = std::move(closed);
    return r;
  }
  const double floor_px = std::max(std::sqrt(2.0) * summary.noise_sigma_px, 1e-6);
  const double accept_px = options.motion.max_rms_to_noise * floor_px;
  const auto t_refine = Clock::now();
  // What is left of the window's budget (live), at least 1 ms.
  auto budgeted = [&] {
    PlanarRefineOptions o = options.refinement;
    if (options.time_budget_ms > 0) o.max_time_ms = std::max(1.0, options.time_budget_ms - MsSince(t_refine));
    return o;
  };
  // Warm start: accepted at the noise floor and not worse than an OK closed form.
  if (options.initial) {
    PlanarMotionSolution warm;
    PlanarRefineSummary ws;
    if (WarmStartSolution(problem, *options.initial, &warm)) {
      const bool refined = RefinePlanarMotion(problem, budgeted(), &warm, &ws) && ws.success;
      r.solve_time_ms += ws.time_ms;
      r.refinement = ws;
      const double closed_rms = summary.ok() ? summary.rms_px : std::numeric_limits<double>::infinity();
      if (refined && ws.final_rms_px <= accept_px && ws.final_rms_px <= closed_rms) {
        r.message = summary.ok() ? "refined from the rig estimate"
                                 : "closed form ill-conditioned (" + summary.message +
                                       "); refined from the rig estimate to the noise floor";
        r.status = PlanarMotionStatus::kOk;
        r.rms_px = ws.final_rms_px;
        r.refined_from = PlanarRefinedFrom::kWarmStart;
        r.solution = std::move(warm);
        return r;
      }
    }
  }
  if (!summary.ok() && !poor_start) return r;
  // docs/math.md §C.1: for smooth motion the closed form is far from the noise floor; Levenberg-Marquardt
  // started from it reaches it. A refinement that fails or increases the RMS keeps the closed form.
  PlanarRefineSummary rs;
  PlanarMotionSolution refined = closed;
  if (RefinePlanarMotion(problem, budgeted(), &refined, &rs) && rs.success && rs.final_rms_px <= rs.initial_rms_px) {
    closed = std::move(refined);
    r.rms_px = rs.final_rms_px;
    r.rms_closed_form_px = rs.initial_rms_px;
    r.refined_from = PlanarRefinedFrom::kClosedForm;
  }
  r.refinement = rs;
  r.solve_time_ms += rs.time_ms;
  if (!summary.ok()) {
    if (!(r.rms_px <= accept_px)) {  // still the closed form's status, no solution
      r.rms_px = summary.rms_px;
      r.refined_from = PlanarRefinedFrom::kNotRefined;
      return r;
    }
    r.status = PlanarMotionStatus::kOk;
    r.message = "closed form ill-conditioned (" + summary.message + "); refinement reached the noise floor";
  }
  r.solution = std::move(closed);
  return r;
}

PlanarProblemBuild BuildPlanarProblem(const io::Observations& obs) {
  PlanarProblemBuild b;
  auto fail = [&](std::string message) {
    b.message = "observations: " + std::move(message);
    b.problem = PlanarMotionProblem();
    return b;
  };
  // camera -> utime -> frame
  std::map<std::string, std::map<int64_t, const io::ObservationFrame*>> by_camera;
  std::set<int64_t> all_utimes;
  std::set<std::pair<std::string, std::string>> given;
  for (const auto& f : obs.frames) {
    auto& m = by_camera[f.camera];
    if (!m.emplace(f.utime, &f).second)
      return fail("camera '" + f.camera + "' has two frames with utime " + std::to_string(f.utime));
    all_utimes.insert(f.utime);
    for (const auto& [pid, uv] : f.points) given.insert({f.camera, pid});
  }
  b.num_frames_given = static_cast<int>(all_utimes.size());
  b.num_points_given = static_cast<int>(given.size());
  std::vector<std::string> camera_ids;
  for (const auto& c : obs.cameras)
    if (by_camera.count(c.id)) camera_ids.push_back(c.id);
  if (camera_ids.empty()) return fail("no frames");
  std::vector<int64_t> utimes;
  for (const auto& [u, f] : by_camera[camera_ids[0]]) {
    bool all = true;
    for (const auto& id : camera_ids) all = all && by_camera[id].count(u) > 0;
    if (all) utimes.push_back(u);
  }
  if (utimes.empty()) return fail("no utime is shared by all cameras (frames are matched by identical utime)");
  PlanarMotionProblem& p = b.problem;
  p.utimes = utimes;
  std::set<std::string> dropped_ids;
  for (const auto& id : camera_ids) {
    const auto& frames = by_camera[id];
    std::map<std::string, int> count;
    for (int64_t u : utimes)
      for (const auto& [pid, uv] : frames.at(u)->points) ++count[pid];
    PlanarCameraObservations c;
    c.id = id;
    for (const auto& [pid, n] : count) {
      if (n == static_cast<int>(utimes.size())) {
        c.point_ids.push_back(pid);
      } else {
        dropped_ids.insert(pid);
        b.dropped_detail.push_back(id + "/" + pid);
      }
    }
    if (c.point_ids.empty()) continue;
    c.W.resize(static_cast<Eigen::Index>(utimes.size()), static_cast<Eigen::Index>(2 * c.point_ids.size()));
    for (std::size_t f = 0; f < utimes.size(); ++f) {
      const auto& pts = frames.at(utimes[f])->points;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
        const Eigen::Vector2d& uv = pts.at(c.point_ids[n]);
        c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n)) = uv.x();
        c.W(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(2 * n + 1)) = uv.y();
      }
    }
    b.num_points_used += static_cast<int>(c.point_ids.size());
    p.cameras.push_back(std::move(c));
  }
  if (p.cameras.empty()) return fail("no point is seen in every frame of its camera");
  b.num_frames_used = static_cast<int>(utimes.size());
  b.dropped.assign(dropped_ids.begin(), dropped_ids.end());
  b.ok = true;
  return b;
}

void AttachProblemBuild(const PlanarProblemBuild& build, PlanarResult* result) {
  result->dropped_points = build.dropped;
  result->num_frames_given = build.num_frames_given;
  result->num_frames_used = build.num_frames_used;
  result->num_points_given = build.num_points_given;
  result->num_points_used = build.num_points_used;
}

bool WarmStartSolution(const PlanarMotionProblem& problem, const PlanarMotionSolution& initial,
                       PlanarMotionSolution* out) {
  out->utimes = problem.utimes;
  const auto F = static_cast<Eigen::Index>(problem.utimes.size());
  out->angle.resize(F);
  out->t.resize(2, F);
  std::map<int64_t, Eigen::Index> frame;
  for (std::size_t f = 0; f < initial.utimes.size(); ++f)
    if (static_cast<Eigen::Index>(f) < initial.angle.size() && static_cast<Eigen::Index>(f) < initial.t.cols())
      frame[initial.utimes[f]] = static_cast<Eigen::Index>(f);
  for (Eigen::Index f = 0; f < F; ++f) {
    auto it = frame.find(problem.utimes[static_cast<std::size_t>(f)]);
    if (it == frame.end()) return false;
    out->angle(f) = initial.angle(it->second);
    out->t.col(f) = initial.t.col(it->second);
  }
  out->axis = initial.axis;
  out->plane_basis = initial.plane_basis;
  out->cameras.clear();
  for (const auto& c : problem.cameras) {
    const PlanarCameraSolution* rc = initial.FindCamera(c.id);
    if (rc == nullptr || !(rc->rho > 0)) return false;
    PlanarCameraSolution cs;
    cs.id = c.id;
    cs.P = rc->P;
    cs.rho = rc->rho;
    cs.point_ids = c.point_ids;
    cs.points.resize(3, static_cast<Eigen::Index>(c.point_ids.size()));
    const Eigen::Matrix<double, 2, 3> C = rc->P.leftCols<3>();
    for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
      const auto ni = static_cast<Eigen::Index>(n);
      if (const auto s = rc->FindPoint(c.point_ids[n])) {
        cs.points.col(ni) = *s;
        continue;
      }
      // A point the warm start does not have yet (e.g. a tag that just came into view).
      Eigen::MatrixXd A(2 * F, 3);
      Eigen::VectorXd y(2 * F);
      for (Eigen::Index f = 0; f < F; ++f) {
        Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
        R.topLeftCorner<2, 2>() = PlanarRotation(out->angle(f));
        A.middleRows<2>(2 * f) = C * R;
        y.segment<2>(2 * f) = Eigen::Vector2d(c.W(f, 2 * ni), c.W(f, 2 * ni + 1)) -
                              C.leftCols<2>() * out->t.col(f) - rc->P.col(3);
      }
      const Eigen::Vector3d sn = linalg::SolveLeastSquares(A, y);
      if (!sn.allFinite()) return false;
      cs.points.col(ni) = sn;
    }
    out->cameras.push_back(std::move(cs));
  }
  return true;
}

}  // namespace rigrecon::planar
