#include "timesync/perspective_offsets.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>

#include <Eigen/Eigenvalues>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "common/check.h"
#include "planar/perspective_projection.h"
#include "planar/perspective_window.h"
#include "timesync/synchronise.h"

namespace rigrecon::timesync {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Residual of one raw sample of camera k (docs/math.md §D.5), pixels: the motion at reference time tau - d
// through the curve's window of 6 motion nodes, (al, t) = sum_j c_j(tau - d) P_j, then
// planar::ProjectPlanarPoint (perspective_projection.h) minus the sample.
// Blocks: 6 node poses (al, t1, t2), d (1, ms), dw (3, rotation increment in rig coordinates right of R0), C (3,
// centre), s (3, point). The segment is fixed when the problem is built (a time that leaves it extrapolates the
// segment's cubic; the problem is rebuilt until no sample changes segment).
struct OffsetReprojection {
  OffsetReprojection(const MotionCurve* curve, int seg, double tau, double u, double v,
                     const camera::CameraModel* intr, const Eigen::Matrix3d& R0)
      : curve_(curve), seg_(seg), tau_(tau), u_(u), v_(v), intr_(intr), R0_(R0) {}
  template <typename T>
  bool operator()(const T* p0, const T* p1, const T* p2, const T* p3, const T* p4, const T* p5, const T* d,
                  const T* dw, const T* C, const T* s, T* r) const {
    const T* p[MotionCurve::kWindow] = {p0, p1, p2, p3, p4, p5};
    T c[MotionCurve::kWindow];
    curve_->Coefficients(seg_, T(tau_) - T(1000.0) * d[0], c);
    T m[3] = {T(0.0), T(0.0), T(0.0)};
    for (int j = 0; j < MotionCurve::kWindow; ++j)
      for (int i = 0; i < 3; ++i) m[i] += c[j] * p[j][i];
    T uv[2];
    if (!planar::ProjectPlanarPoint(m[0], m[1], m[2], dw, C, s, R0_, *intr_, uv)) return false;
    r[0] = uv[0] - u_;
    r[1] = uv[1] - v_;
    return true;
  }
  const MotionCurve* curve_;
  int seg_;
  double tau_, u_, v_;
  const camera::CameraModel* intr_;
  Eigen::Matrix3d R0_;
};

double MedianStep(const std::vector<int64_t>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(static_cast<double>(t[i] - t[i - 1]));
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// The parameters of the joint adjustment.
struct JointState {
  std::vector<std::array<double, 3>> pose;            // F motion nodes (al unwrapped, t1, t2)
  std::vector<double> d_ms;                           // K offsets (ms); d_ms[0] = 0, constant
  std::vector<Eigen::Matrix3d> R0;                    // K
  std::vector<std::array<double, 3>> dw, C;           // K
  std::vector<std::vector<std::array<double, 3>>> S;  // K x N_k (the solution camera's points)
  std::vector<int> solution_camera;                   // problem camera -> index in the solution
};

}  // namespace

MotionCurve::MotionCurve(const std::vector<int64_t>& utimes, const Eigen::VectorXd& angle, const Eigen::Matrix2Xd& t,
                         int tangent_points) {
  const std::size_t F = utimes.size();
  RIGRECON_CHECK(F >= static_cast<std::size_t>(kWindow) && static_cast<std::size_t>(angle.size()) == F &&
                 static_cast<std::size_t>(t.cols()) == F);
  RIGRECON_CHECK(tangent_points == 3 || tangent_points == 5);
  origin_ = utimes[0];
  for (std::size_t f = 0; f < F; ++f) {
    RIGRECON_CHECK(f == 0 || utimes[f] > utimes[f - 1]);
    T_.push_back(static_cast<double>(utimes[f] - origin_));
    const auto fi = static_cast<Eigen::Index>(f);
    double a = angle[fi];
    if (f > 0) a = P_.back()[0] + std::remainder(a - P_.back()[0], 2.0 * M_PI);  // unwrapped
    P_.push_back({a, t(0, fi), t(1, fi)});
  }
  const int n = static_cast<int>(F), half = tangent_points / 2;  // stencil: [i - half, i + half], shifted at ends
  for (int i = 0; i < n; ++i) {
    // The stencil around i, shifted inwards at the ends (always tangent_points nodes).
    const int a = std::clamp(i - half, 0, n - tangent_points), b = a + tangent_points - 1;
    stencil_lo_.push_back(a);
    std::vector<double> w;
    const auto xi = T_[static_cast<std::size_t>(i)];
    for (int j = a; j <= b; ++j) {  // derivative at x_i of the Lagrange basis polynomial of node j
      const auto xj = T_[static_cast<std::size_t>(j)];
      double wj = 0.0;
      if (j == i) {
        for (int m = a; m <= b; ++m)
          if (m != i) wj += 1.0 / (xi - T_[static_cast<std::size_t>(m)]);
      } else {
        wj = 1.0 / (xj - xi);
        for (int m = a; m <= b; ++m)
          if (m != i && m != j) wj *= (xi - T_[static_cast<std::size_t>(m)]) / (xj - T_[static_cast<std::size_t>(m)]);
      }
      w.push_back(wj);
    }
    w_.push_back(std::move(w));
  }
  // Every node's value is constrained by the samples at it (end segments use shifted stencils: still O(h^4)
  // tangents, larger constants).
  lo_ = T_.front();
  hi_ = T_.back();
}

double MotionCurve::Weight(std::size_t node, std::size_t of) const {
  const auto lo = static_cast<std::size_t>(stencil_lo_[node]);
  return of >= lo && of - lo < w_[node].size() ? w_[node][of - lo] : 0.0;
}

int MotionCurve::Segment(double time) const {
  const auto it = std::upper_bound(T_.begin(), T_.end(), time);
  const auto i = static_cast<int>(it - T_.begin()) - 1;
  return std::clamp(i, 0, static_cast<int>(T_.size()) - 2);
}

int MotionCurve::Window(int seg) const {
  // Both tangent stencils of the segment lie in [min lo, max hi] (at most 6 nodes for 5-point stencils).
  const int n = num_nodes();
  const int lo = std::min(stencil_lo_[static_cast<std::size_t>(seg)], stencil_lo_[static_cast<std::size_t>(seg) + 1]);
  return std::clamp(lo, 0, n - kWindow);
}

void MotionCurve::Evaluate(double time, double out[3]) const {
  const int seg = Segment(time), lo = Window(seg);
  double c[kWindow];
  Coefficients(seg, time, c);
  for (int i = 0; i < 3; ++i) {
    out[i] = 0.0;
    for (int j = 0; j < kWindow; ++j) out[i] += c[j] * P_[static_cast<std::size_t>(lo + j)][static_cast<std::size_t>(i)];
  }
}

void PerspectiveOffsetOptions::Check() const {
  auto bad = [](const std::string& what) { throw InputError("perspective offset options: " + what); };
  if (tangent_points != 3 && tangent_points != 5) bad("tangent_points must be 3 or 5");
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (max_rounds < 1) bad("max_rounds must be >= 1");
  if (!(stop_std_fraction > 0.0 && stop_std_fraction <= 1.0)) bad("stop_std_fraction must be in (0, 1]");
  if (!(max_offset_us > 0.0) || !std::isfinite(max_offset_us)) bad("max_offset_us must be positive");
  if (!(max_std_us > 0.0)) bad("max_std_us must be > 0");
  if (!(min_noise_sigma_px >= 0.0) || !std::isfinite(min_noise_sigma_px)) bad("min_noise_sigma_px must be >= 0");
  if (min_samples < 8) bad("min_samples must be >= 8");
  if (!(max_anchor_rms_px > 0.0)) bad("max_anchor_rms_px must be > 0");
  if (!(min_scan_contrast > 0.0) || !std::isfinite(min_scan_contrast)) bad("min_scan_contrast must be > 0");
}

bool RefineOffsetsInBundleAdjustment(const TimeOffsetProblem& problem,
                                     const std::vector<camera::CameraModel>& intrinsics,
                                     const PerspectiveOffsetOptions& options, int clock_camera,
                                     planar::PerspectivePlanarSolution* solution, std::vector<double>* offsets_us,
                                     TimeOffsetSummary* summary) {
  const auto t0 = Clock::now();
  *summary = TimeOffsetSummary{};
  const std::size_t K = problem.cameras.size();
  auto fail = [&](TimeOffsetStatus s, std::string m) {
    summary->status = s;
    summary->message = std::move(m);
    summary->total_ms = summary->refine_ms = MsSince(t0);
    return false;
  };
  if (K < 2 || intrinsics.size() != K || offsets_us->size() != K || clock_camera < 0 ||
      static_cast<std::size_t>(clock_camera) >= K)
    return fail(TimeOffsetStatus::kInvalidInput,
                "fewer than 2 cameras, cameras, intrinsics and offsets differ in number, or a bad clock camera");
  const auto A = static_cast<std::size_t>(clock_camera);
  const planar::PerspectivePlanarSolution& sol = *solution;
  const auto F = static_cast<std::size_t>(sol.angle.size());
  if (F < static_cast<std::size_t>(MotionCurve::kWindow) || sol.utimes.size() != F ||
      static_cast<std::size_t>(sol.t.cols()) != F)
    return fail(TimeOffsetStatus::kTooShortOverlap, "the solution has fewer than 6 frames");
  for (std::size_t f = 1; f < F; ++f)
    if (sol.utimes[f] <= sol.utimes[f - 1])
      return fail(TimeOffsetStatus::kInvalidInput, "the solution's utimes are not increasing");
  if (!sol.angle.allFinite() || !sol.t.allFinite())
    return fail(TimeOffsetStatus::kInvalidInput, "the solution's motion is not finite");
  for (std::size_t k = 0; k < K; ++k)
    if (!std::isfinite((*offsets_us)[k])) return fail(TimeOffsetStatus::kInvalidInput, "a start offset is not finite");

  // The state: motion nodes (unwrapped, as the curve), each camera's offset, pose and points.
  const MotionCurve start_curve(sol.utimes, sol.angle, sol.t, options.tangent_points);
  JointState st;
  for (std::size_t f = 0; f < F; ++f) st.pose.push_back(start_curve.node(static_cast<int>(f)));
  summary->frame_period_us = MedianStep(sol.utimes);
  summary->cameras.resize(K);
  summary->motion_rank = 5;
  std::vector<std::map<std::string, int>> column(K);
  for (std::size_t k = 0; k < K; ++k) {
    summary->cameras[k].id = problem.cameras[k].id;
    int found = -1;
    for (std::size_t i = 0; i < sol.cameras.size(); ++i)
      if (sol.cameras[i].id == problem.cameras[k].id) found = static_cast<int>(i);
    if (found < 0) return fail(TimeOffsetStatus::kTooFewPoints, "camera '" + problem.cameras[k].id + "' is not in the solution");
    const planar::PerspectiveCameraSolution& cam = sol.cameras[static_cast<std::size_t>(found)];
    st.solution_camera.push_back(found);
    st.d_ms.push_back(1e-3 * ((*offsets_us)[k] - (*offsets_us)[A]));  // relative to the solution's clock
    const Eigen::Matrix3d R = cam.T_camera_rig.topLeftCorner<3, 3>();
    const Eigen::Vector3d C = -R.transpose() * cam.T_camera_rig.topRightCorner<3, 1>();
    st.R0.push_back(R);
    st.dw.push_back({0.0, 0.0, 0.0});
    st.C.push_back({C.x(), C.y(), C.z()});
    std::vector<std::array<double, 3>> pts;
    for (Eigen::Index n = 0; n < cam.points.cols(); ++n) {
      pts.push_back({cam.points(0, n), cam.points(1, n), cam.points(2, n)});
      column[k][cam.point_ids[static_cast<std::size_t>(n)]] = static_cast<int>(n);
    }
    st.S.push_back(std::move(pts));
  }

  // Build and solve until no sample's segment changes (at most 4 builds).
  ceres::Solver::Summary cs;
  std::vector<std::vector<std::pair<double, int>>> used(K);  // per camera: (tau, segment) of each sample in the build
  std::unique_ptr<ceres::Problem> cp;
  std::unique_ptr<MotionCurve> curve;
  std::vector<int> samples(K, 0), points(K, 0), behind(K, 0);  // behind: points left out (not in front)
  int total_iterations = 0, builds = 0;
  for (bool changed = true; changed && builds < 4; ++builds) {
    changed = false;
    Eigen::VectorXd angle(static_cast<Eigen::Index>(F));
    Eigen::Matrix2Xd t(2, static_cast<Eigen::Index>(F));
    for (std::size_t f = 0; f < F; ++f) {
      angle[static_cast<Eigen::Index>(f)] = st.pose[f][0];
      t.col(static_cast<Eigen::Index>(f)) = Eigen::Vector2d(st.pose[f][1], st.pose[f][2]);
    }
    curve = std::make_unique<MotionCurve>(sol.utimes, angle, t, options.tangent_points);
    ceres::Problem::Options po;
    cp = std::make_unique<ceres::Problem>(po);
    for (std::size_t k = 0; k < K; ++k) {
      samples[k] = points[k] = 0;
      used[k].clear();
      const double d_us = 1000.0 * st.d_ms[k];
      std::vector<bool> used_point(st.S[k].size(), false);
      behind[k] = 0;
      for (const PointTrack& pt : problem.cameras[k].points) {
        const auto it = column[k].find(pt.id);
        if (it == column[k].end()) continue;
        double* s = st.S[k][static_cast<std::size_t>(it->second)].data();
        // A point whose image cannot be formed at the current state for one of its samples (behind the camera, or
        // not finite) is left out of this build: a start from the tracks can place a point seen briefly at a grazing
        // angle behind its camera, and Ceres cannot start from an infeasible point (measured on the table rig's
        // first 5 s: 2 of 100 points, "Residual and Jacobian evaluation failed"). Its other samples go with it, so
        // that every point in the adjustment has positive depth in its camera.
        std::vector<std::pair<OffsetReprojection*, std::pair<double, int>>> candidates;
        bool feasible = true;
        for (const TrackSample& smp : pt.samples) {
          const double tau = static_cast<double>(smp.utime - curve->origin());
          if (tau - d_us < curve->first_time() || tau - d_us > curve->last_time()) continue;
          if (!std::isfinite(smp.u) || !std::isfinite(smp.v)) continue;
          const int seg = curve->Segment(tau - d_us), lo = curve->Window(seg);
          auto* functor = new OffsetReprojection(curve.get(), seg, tau, smp.u, smp.v, &intrinsics[k], st.R0[k]);
          candidates.push_back({functor, {tau, seg}});
          const auto pose = [&](int j) { return st.pose[static_cast<std::size_t>(lo + j)].data(); };
          double r[2];
          feasible = feasible && (*functor)(pose(0), pose(1), pose(2), pose(3), pose(4), pose(5), &st.d_ms[k],
                                            st.dw[k].data(), st.C[k].data(), s, r) &&
                     std::isfinite(r[0]) && std::isfinite(r[1]);
        }
        if (!feasible) {
          for (auto& c : candidates) delete c.first;
          if (!candidates.empty()) ++behind[k];
          continue;
        }
        for (auto& [functor, ts] : candidates) {
          const int lo = curve->Window(ts.second);
          std::vector<double*> blocks;
          for (int j = 0; j < MotionCurve::kWindow; ++j) blocks.push_back(st.pose[static_cast<std::size_t>(lo + j)].data());
          blocks.insert(blocks.end(), {&st.d_ms[k], st.dw[k].data(), st.C[k].data(), s});
          used[k].push_back(ts);
          auto* cost = new ceres::AutoDiffCostFunction<OffsetReprojection, 2, 3, 3, 3, 3, 3, 3, 1, 3, 3, 3>(functor);
          cp->AddResidualBlock(cost, nullptr, blocks);
          ++samples[k];
          used_point[static_cast<std::size_t>(it->second)] = true;
        }
      }
      for (std::size_t n = 0; n < st.S[k].size(); ++n) points[k] += used_point[n] ? 1 : 0;
      if (samples[k] < options.min_samples) {
        return fail(TimeOffsetStatus::kTooFewPoints,
                    "camera '" + problem.cameras[k].id + "' has " + std::to_string(samples[k]) +
                        " samples of reconstructed points inside the motion's span (< " +
                        std::to_string(options.min_samples) + ")");
      }
    }
    // The gauge of docs/math.md §D.3, as the perspective bundle adjustment holds it: frame 0's pose; camera 0's
    // centre and its rotation about the axis; every other camera's height; one translation coordinate of the
    // frame farthest from frame 0 (scale). And the reference's offset.
    cp->SetParameterBlockConstant(&st.d_ms[A]);
    if (cp->HasParameterBlock(st.pose[0].data())) cp->SetParameterBlockConstant(st.pose[0].data());
    cp->SetParameterBlockConstant(st.C[A].data());
    cp->SetManifold(st.dw[A].data(), new ceres::SubsetManifold(3, {2}));
    for (std::size_t k = 0; k < K; ++k)
      if (k != A) cp->SetManifold(st.C[k].data(), new ceres::SubsetManifold(3, {2}));
    std::size_t far = 0;
    double far_d = 0.0;
    for (std::size_t f = 1; f < F; ++f) {
      const double dd = std::hypot(st.pose[f][1] - st.pose[0][1], st.pose[f][2] - st.pose[0][2]);
      if (dd > far_d && cp->HasParameterBlock(st.pose[f].data())) {
        far_d = dd;
        far = f;
      }
    }
    if (far > 0) {
      const int coord = std::abs(st.pose[far][1] - st.pose[0][1]) >= std::abs(st.pose[far][2] - st.pose[0][2]) ? 1 : 2;
      cp->SetManifold(st.pose[far].data(), new ceres::SubsetManifold(3, {coord}));
    }
    ceres::Solver::Options so;
    // Sparse Cholesky of the normal equations: the motion nodes form a band (each sample touches 6 adjacent
    // nodes), the cameras and points a small dense block coupled to every node; eliminating the points first
    // (Schur) would make the node block dense (every point is seen at every frame).
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.initial_trust_region_radius = 1e8;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = 1e-10;  // relative cost change: below what the offsets' std resolves
    so.parameter_tolerance = 1e-12;
    so.gradient_tolerance = 1e-16;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solve(so, cp.get(), &cs);
    total_iterations += static_cast<int>(cs.iterations.size());
    if (!cs.IsSolutionUsable()) return fail(TimeOffsetStatus::kNumericalFailure, "adjustment failed: " + cs.message);
    // A sample whose time left its segment at the new offsets: rebuild with the new segments.
    for (std::size_t k = 0; k < K && !changed; ++k) {
      const double d_us = 1000.0 * st.d_ms[k];
      for (const auto& [tau, seg] : used[k])
        if (curve->Segment(tau - d_us) != seg) {
          changed = true;
          break;
        }
    }
  }
  summary->iterations = total_iterations;
  summary->rounds = builds;

  // Std: cov = (J^T J)^-1 with the gauge held (constant blocks and manifolds), scaled by the residual sigma; the
  // offset relative to camera 0 is e_k - e_0 (e relative to the solution's clock, e_A = 0).
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = 1;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (std::size_t k = 0; k < K; ++k)
    if (k != A) blocks.emplace_back(&st.d_ms[k], &st.d_ms[k]);
  if (A != 0)
    for (std::size_t k = 1; k < K; ++k)
      if (k != A) blocks.emplace_back(&st.d_ms[k], &st.d_ms[0]);
  const bool have_cov = cov.Compute(blocks, cp.get());
  auto covariance = [&](std::size_t i, std::size_t j) {  // of e_i, e_j; 0 for the constant e_A
    double c = 0.0;
    if (i == A || j == A || !have_cov) return have_cov ? 0.0 : std::numeric_limits<double>::infinity();
    if (!cov.GetCovarianceBlock(&st.d_ms[i], &st.d_ms[j], &c)) return std::numeric_limits<double>::infinity();
    return c;
  };
  // H_dd (an offset's information if everything else were known), for the observability.
  ceres::Problem::EvaluateOptions eo;
  std::vector<std::size_t> eo_camera;
  for (std::size_t k = 0; k < K; ++k)
    if (k != A) {
      eo.parameter_blocks.push_back(&st.d_ms[k]);
      eo_camera.push_back(k);
    }
  double cost = 0.0;
  ceres::CRSMatrix crs;
  std::vector<double> Hdd(K, 0.0);
  if (cp->Evaluate(eo, &cost, nullptr, nullptr, &crs))
    for (std::size_t i = 0; i < crs.values.size(); ++i)
      Hdd[eo_camera[static_cast<std::size_t>(crs.cols[i])]] += crs.values[i] * crs.values[i];
  int nsamples = 0, nparams = 0;
  for (std::size_t k = 0; k < K; ++k) nsamples += samples[k];
  {
    std::vector<double*> all;
    cp->GetParameterBlocks(&all);
    for (double* b : all)
      if (!cp->IsParameterBlockConstant(b)) nparams += cp->ParameterBlockTangentSize(b);
  }
  summary->num_samples = nsamples;
  const double dof = 2.0 * nsamples - nparams;
  const double sigma = std::max(dof > 0 ? std::sqrt(2.0 * cost / dof) : 0.0, options.min_noise_sigma_px);
  summary->noise_sigma_px = sigma;
  summary->rms_px = nsamples > 0 ? std::sqrt(2.0 * cost / nsamples) : 0.0;
  summary->status = TimeOffsetStatus::kOk;
  for (std::size_t k = 0; k < K; ++k) {
    CameraTimeOffset& out = summary->cameras[k];
    out.num_points = points[k];
    out.num_samples = samples[k];
    if (k == 0) {
      (*offsets_us)[0] = 0.0;
      out.observability = 1.0;
      continue;
    }
    double var = covariance(k, k) + covariance(0, 0) - 2.0 * covariance(k, 0);
    if (!(var > 0.0)) var = std::numeric_limits<double>::infinity();
    out.offset_us = 1000.0 * (st.d_ms[k] - st.d_ms[0]);
    out.std_us = 1000.0 * sigma * std::sqrt(var);
    const std::size_t free = k == A ? 0 : k;  // the camera whose offset moved (the reference's when k is the clock)
    const double vf = covariance(free, free);
    out.observability = std::isfinite(vf) && vf > 0.0 && Hdd[free] > 0.0 ? std::clamp(1.0 / (Hdd[free] * vf), 0.0, 1.0) : 0.0;
    (*offsets_us)[k] = out.offset_us;
    char buf[200];
    // Only the std decides here: with free motion nodes the observability share is small for every motion (the
    // nodes absorb most of an offset's information, measured 1e-4 with a 45 us std on the table rig); degenerate
    // motion is judged by the start's scan (docs/math.md §D.5).
    if (!(out.std_us <= options.max_std_us)) {
      std::snprintf(buf, sizeof buf,
                    "camera '%s': offset std %.3g us, observability %.3g (degenerate motion, docs/math.md §D.2)",
                    out.id.c_str(), out.std_us, out.observability);
      summary->status = TimeOffsetStatus::kOffsetsUnobservable;
      summary->message = buf;
    } else if (std::abs(out.offset_us) >= options.max_offset_us && summary->status == TimeOffsetStatus::kOk) {
      std::snprintf(buf, sizeof buf, "camera '%s': offset %.1f us reaches the bound %.0f us", out.id.c_str(),
                    out.offset_us, options.max_offset_us);
      summary->status = TimeOffsetStatus::kOffsetOutOfRange;
      summary->message = buf;
    }
  }
  // The adjusted solution (angles wrapped as the solver writes them).
  for (std::size_t f = 0; f < F; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    solution->angle[fi] = std::remainder(st.pose[f][0], 2.0 * M_PI);
    solution->t.col(fi) = Eigen::Vector2d(st.pose[f][1], st.pose[f][2]);
  }
  for (std::size_t k = 0; k < K; ++k) {
    Eigen::Matrix3d E;
    ceres::AngleAxisToRotationMatrix(st.dw[k].data(), E.data());
    const Eigen::Matrix3d R = st.R0[k] * E;
    auto& c = solution->cameras[static_cast<std::size_t>(st.solution_camera[k])];
    c.T_camera_rig.setIdentity();
    c.T_camera_rig.topLeftCorner<3, 3>() = R;
    c.T_camera_rig.topRightCorner<3, 1>() = -R * Eigen::Vector3d(st.C[k][0], st.C[k][1], st.C[k][2]);
    for (std::size_t n = 0; n < st.S[k].size(); ++n)
      for (int i = 0; i < 3; ++i) c.points(i, static_cast<Eigen::Index>(n)) = st.S[k][n][static_cast<std::size_t>(i)];
  }
  int left_out = 0;
  for (int b : behind) left_out += b;
  if (left_out > 0) {
    summary->message += std::string(summary->message.empty() ? "" : "; ") + std::to_string(left_out) +
                        " point track(s) left out: not in front of their camera at the start";
  }
  summary->total_ms = summary->refine_ms = MsSince(t0);
  return summary->IsOk();
}

namespace {

// Camera k's undistorted samples against a motion curve: the per-point 15x15 normal matrices of the algebraic
// equations (M_1 - x M_3) m = 0, (M_2 - y M_3) m = 0 at a trial offset (docs/math.md §D.5).
class AlgebraicFit {
 public:
  AlgebraicFit(const CameraTracks& tracks, const camera::CameraModel& intrinsics, const MotionCurve& motion)
      : motion_(motion) {
    const int F = motion.num_nodes();
    for (int i = 0; i < F; ++i) {
      if (i > 0) period_ += (motion.node_time(i) - motion.node_time(i - 1)) / (F - 1);
      tscale_ += (std::pow(motion.node(i)[1], 2) + std::pow(motion.node(i)[2], 2)) / F;
    }
    tscale_ = tscale_ > 0.0 ? 1.0 / std::sqrt(tscale_) : 1.0;  // t to O(1) for conditioning
    const camera::Undistorter und(intrinsics);
    for (const PointTrack& pt : tracks.points) {
      std::vector<Sample> v;
      for (const TrackSample& smp : pt.samples) {
        const camera::UnprojectResult r = und.Unproject(Eigen::Vector2d(smp.u, smp.v));
        if (r.ok()) v.push_back({static_cast<double>(smp.utime - motion.origin()), r.xy.x(), r.xy.y()});
      }
      if (v.size() >= 16) {
        total_rows_ += 2 * static_cast<int>(v.size());
        ids_.push_back(pt.id);
        pts_.push_back(std::move(v));
      }
    }
  }
  int num_points() const { return static_cast<int>(pts_.size()); }
  double period() const { return period_; }
  // Normal matrix of point n at offset d; rows used in *rows (< 16: too few inside the motion's span).
  Eigen::Matrix<double, 15, 15> Normal(std::size_t n, double d, int* rows) const {
    Eigen::Matrix<double, 15, 15> N = Eigen::Matrix<double, 15, 15>::Zero();
    *rows = 0;
    for (const Sample& smp : pts_[n]) {
      const double T = smp.tau - d;
      if (T < motion_.first_time() || T > motion_.last_time()) continue;
      const Eigen::Matrix<double, 5, 1> m = Functions(T);
      Eigen::Matrix<double, 15, 1> a = Eigen::Matrix<double, 15, 1>::Zero(), b = a;
      a.segment<5>(0) = m;
      a.segment<5>(10) = -smp.x * m;
      b.segment<5>(5) = m;
      b.segment<5>(10) = -smp.y * m;
      N.noalias() += a * a.transpose() + b * b.transpose();
      *rows += 2;
    }
    return N;
  }
  // The camera's joint homogeneous system at offset d: the columns of t1, t2 of every point's M are the same
  // (R_c e1, R_c e2, one scale for the camera), the others per point. Unknowns: [a (3), b (3), per point
  // (c_cos, c_sin, c_1) (9)]; the normal matrix scattered from the points' 15x15 ones. Points with too few rows
  // inside the span are left out (*used: which).
  Eigen::MatrixXd JointNormal(double d, int* rows, std::vector<std::size_t>* used) const {
    std::vector<Eigen::Matrix<double, 15, 15>> Ns;
    *rows = 0;
    used->clear();
    for (std::size_t n = 0; n < pts_.size(); ++n) {
      int r = 0;
      Eigen::Matrix<double, 15, 15> N = Normal(n, d, &r);
      if (r < 16) continue;
      Ns.push_back(N);
      used->push_back(n);
      *rows += r;
    }
    const auto P = static_cast<Eigen::Index>(6 + 9 * Ns.size());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P, P);
    for (std::size_t q = 0; q < Ns.size(); ++q) {
      Eigen::Index idx[15];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 5; ++j)
          idx[5 * i + j] = j == 2 ? i : j == 3 ? 3 + i
                                              : static_cast<Eigen::Index>(6 + 9 * q) + (j == 0 ? 0 : j == 1 ? 3 : 6) + i;
      for (int u = 0; u < 15; ++u)
        for (int v = 0; v < 15; ++v) H(idx[u], idx[v]) += Ns[q](u, v);
    }
    return H;
  }
  // Mean squared algebraic residual per row at offset d (inf when fewer than half of the rows); rows in *rows.
  double Cost(double d, int* rows) const {
    std::vector<std::size_t> used;
    const Eigen::MatrixXd H = JointNormal(d, rows, &used);
    if (used.empty()) return std::numeric_limits<double>::infinity();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H, Eigen::EigenvaluesOnly);
    const double sum = std::max(es.eigenvalues()[0], 0.0);
    // At least half of the camera's samples inside the motion's span: over a short overlap the free parameters
    // absorb any shift (spurious minima at the ends of the scan).
    return *rows >= std::max(32, total_rows_ / 2) ? sum / *rows : std::numeric_limits<double>::infinity();
  }
  // The camera's pose and points from the joint solution at offset d (docs/math.md §D.5): M_n ∝ [R_c (s_x, s_y, 0),
  // R_c (-s_y, s_x, 0), R_c e1, R_c e2, s_z R_c e3 + t_c] (columns for cos, sin, t1, t2, 1). False if none fits.
  bool Camera(double d, planar::PerspectiveCameraSolution* cam) const {
    int rows = 0;
    std::vector<std::size_t> used;
    const Eigen::MatrixXd H = JointNormal(d, &rows, &used);
    if (used.empty()) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
    Eigen::VectorXd v = es.eigenvectors().col(0);
    Eigen::Vector3d a = tscale_ * v.segment<3>(0), b = tscale_ * v.segment<3>(3);  // m carried tscale t
    double lambda = 0.5 * (a.norm() + b.norm());
    if (!(lambda > 0.0)) return false;
    // Sign: points in front (X_c[2] > 0 on average over the samples).
    double depth = 0.0;
    for (std::size_t q = 0; q < used.size(); ++q)
      for (const Sample& smp : pts_[used[q]]) {
        const double T = std::clamp(smp.tau - d, motion_.first_time(), motion_.last_time());
        const Eigen::Matrix<double, 5, 1> m = Functions(T);
        const auto o = static_cast<Eigen::Index>(6 + 9 * q);
        depth += v[o + 2] * m[0] + v[o + 5] * m[1] + v[2] * m[2] + v[5] * m[3] + v[o + 8];
      }
    if (depth < 0.0) lambda = -lambda;
    v /= lambda;
    a /= lambda;
    b /= lambda;
    Eigen::Matrix3d Rm;
    Rm << a, b, a.cross(b);
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(Rm, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
    if (R.determinant() < 0) {
      Eigen::Matrix3d U = svd.matrixU();
      U.col(2) *= -1.0;
      R = U * svd.matrixV().transpose();
    }
    Eigen::Vector3d tc = Eigen::Vector3d::Zero();
    for (std::size_t q = 0; q < used.size(); ++q) tc += v.segment<3>(static_cast<Eigen::Index>(6 + 9 * q) + 6) / used.size();
    cam->point_ids.clear();
    cam->points.resize(3, static_cast<Eigen::Index>(used.size()));
    for (std::size_t q = 0; q < used.size(); ++q) {
      const auto o = static_cast<Eigen::Index>(6 + 9 * q);
      const Eigen::Vector3d c0 = R.transpose() * v.segment<3>(o), c1 = R.transpose() * v.segment<3>(o + 3);
      const double sz = R.col(2).dot(v.segment<3>(o + 6) - tc);
      cam->points.col(static_cast<Eigen::Index>(q)) = Eigen::Vector3d(0.5 * (c0.x() + c1.y()), 0.5 * (c0.y() - c1.x()), sz);
      cam->point_ids.push_back(ids_[used[q]]);
    }
    cam->T_camera_rig.setIdentity();
    cam->T_camera_rig.topLeftCorner<3, 3>() = R;
    cam->T_camera_rig.topRightCorner<3, 1>() = tc;
    return true;
  }

 private:
  struct Sample {
    double tau, x, y;
  };
  Eigen::Matrix<double, 5, 1> Functions(double T) const {
    double m3[3];
    motion_.Evaluate(T, m3);
    return Eigen::Matrix<double, 5, 1>(std::cos(m3[0]), std::sin(m3[0]), tscale_ * m3[1], tscale_ * m3[2], 1.0);
  }
  const MotionCurve& motion_;
  double period_ = 0.0, tscale_ = 0.0;
  int total_rows_ = 0;
  std::vector<std::string> ids_;
  std::vector<std::vector<Sample>> pts_;
};

}  // namespace

OffsetScan ScanOffset(const CameraTracks& tracks, const camera::CameraModel& intrinsics, const MotionCurve& motion,
                      double lo_us, double hi_us) {
  OffsetScan out;
  const AlgebraicFit fit(tracks, intrinsics, motion);
  const double period = fit.period();
  out.num_points = fit.num_points();
  if (out.num_points == 0 || !(period > 0.0)) {
    out.message = "camera '" + tracks.id + "' has no track of 16 or more samples";
    return out;
  }
  int rows = 0;  // of the last evaluation
  auto cost = [&](double d) { return fit.Cost(d, &rows); };
  // Coarse (half a frame), then fine (1/8 frame) about the minimum, then a parabola.
  double best = lo_us, best_cost = std::numeric_limits<double>::infinity();
  for (double d = lo_us; d <= hi_us + 1e-9; d += 0.5 * period) {
    const double c = cost(d);
    if (c < best_cost) best_cost = c, best = d;
  }
  if (!std::isfinite(best_cost)) {
    out.message = "camera '" + tracks.id + "': its tracks do not overlap the motion's span at any trial offset";
    return out;
  }
  const double coarse = best;
  for (double d = coarse - 0.5 * period; d <= coarse + 0.5 * period + 1e-9; d += 0.125 * period) {
    const double c = cost(d);
    if (c < best_cost) best_cost = c, best = d;
  }
  const double h = 0.125 * period, cm = cost(best - h), cp = cost(best + h);
  const double den = cm - 2.0 * best_cost + cp;
  double refined = best;
  if (std::isfinite(cm) && std::isfinite(cp) && den > 0.0) refined = best + 0.5 * h * (cm - cp) / den;
  out.offset_us = std::clamp(refined, best - h, best + h);
  out.residual = cost(out.offset_us);
  const int rows_min = rows;
  const double away = std::min(cost(out.offset_us - 3.0 * period), cost(out.offset_us + 3.0 * period));
  // Relative rise over the relative spread of a mean of `rows` squared residuals (sqrt(2 / rows)): a z-score.
  out.contrast = (away / std::max(out.residual, 1e-300) - 1.0) * std::sqrt(0.5 * rows_min);  // both 0: < 0
  out.ok = std::isfinite(out.offset_us);
  out.ok = out.ok && fit.Camera(out.offset_us, &out.camera);
  if (!out.ok) out.message = "camera '" + tracks.id + "': no pose from its tracks at the scanned offset";
  return out;
}

TimeOffsetProblem UndistortedProblem(const TimeOffsetProblem& problem,
                                     const std::vector<camera::CameraModel>& intrinsics) {
  RIGRECON_CHECK_EQ(problem.cameras.size(), intrinsics.size());
  TimeOffsetProblem out = problem;
  for (std::size_t k = 0; k < out.cameras.size(); ++k) {
    const camera::Undistorter und(intrinsics[k]);
    const auto& Kk = intrinsics[k].K;
    for (PointTrack& pt : out.cameras[k].points) {
      std::vector<TrackSample> kept;
      for (const TrackSample& s : pt.samples) {
        const camera::UnprojectResult r = und.Unproject(Eigen::Vector2d(s.u, s.v));
        if (r.ok()) kept.push_back({s.utime, Kk[0] * r.xy.x() + Kk[2], Kk[1] * r.xy.y() + Kk[3]});
      }
      pt.samples = std::move(kept);
    }
  }
  return out;
}

std::string PerspectiveOffsetSummary::BriefReport() const {
  std::string s = "perspective " + offsets.BriefReport();
  char buf[200];
  std::snprintf(buf, sizeof buf, "; %d rounds (last change %.3g std), start %.0f ms, solves %.0f ms, offsets %.0f ms",
                rounds, max_change_over_std.empty() ? 0.0 : max_change_over_std.back(), start_ms, solve_ms,
                offsets_ms);
  s += buf;
  return s;
}

namespace {

// One camera's tracks as observations (its frames by utime), for the single-camera solve of the start.
io::Observations CameraObservations(const CameraTracks& tracks, const camera::CameraModel& intr) {
  io::Observations obs;
  obs.cameras.push_back({tracks.id, intr.image_size[0], intr.image_size[1],
                         Eigen::Vector4d(intr.K[0], intr.K[1], intr.K[2], intr.K[3]), intr.distortion});
  std::map<int64_t, io::ObservationFrame> frames;
  for (const PointTrack& pt : tracks.points)
    for (const TrackSample& smp : pt.samples) {
      io::ObservationFrame& f = frames[smp.utime];
      f.utime = smp.utime;
      f.camera = tracks.id;
      f.points[pt.id] = Eigen::Vector2d(smp.u, smp.v);
    }
  for (auto& [u, f] : frames) obs.frames.push_back(std::move(f));
  return obs;
}

}  // namespace

bool EstimatePerspectiveOffsetsFromTracks(const TimeOffsetProblem& problem,
                                          const std::vector<camera::CameraModel>& intrinsics,
                                          const PerspectiveOffsetOptions& options,
                                          const planar::PlanarPipelineOptions& solve,
                                          PerspectiveOffsetSummary* summary, std::vector<double>* offsets_out,
                                          planar::PerspectivePlanarSolution* solution_out) {
  const auto t0 = Clock::now();
  *summary = PerspectiveOffsetSummary{};
  TimeOffsetSummary& res = summary->offsets;
  TimeOffsetSummary& st = summary->start;
  auto fail = [&](TimeOffsetStatus s, std::string m) {
    res.status = s;
    res.message = std::move(m);
    summary->total_ms = MsSince(t0);
    return false;
  };
  const std::size_t K = problem.cameras.size();
  if (K < 2 || intrinsics.size() != K)
    return fail(TimeOffsetStatus::kInvalidInput, "fewer than 2 cameras with frames, or intrinsics for not every one");
  planar::PlanarPipelineOptions persp = solve;
  persp.camera_model = planar::PlanarCameraModel::kPerspective;

  // 1. Start (docs/math.md §D.5): the anchor camera (the reference unless it has fewer than 4 tracks, then the one
  //    with the most) alone gives the motion on its clock; every other camera's offset and pose by the scan.
  const auto t_start = Clock::now();
  auto start_fail = [&](TimeOffsetStatus status, std::string m) {
    st.status = status;
    st.message = std::move(m);
    summary->start_ms = st.total_ms = MsSince(t_start);
    res = st;
    res.message = "perspective start: " + res.message;
    summary->total_ms = MsSince(t0);
    return false;
  };
  // Candidates: the reference (with >= 4 tracks), then the others by number of tracks; the first whose solve
  // reaches max_anchor_rms_px (a single camera's solve can end in a local minimum) is the anchor.
  std::vector<std::size_t> order;
  if (problem.cameras[0].points.size() >= 4) order.push_back(0);
  std::vector<std::size_t> rest;
  for (std::size_t k = 1; k < K; ++k) rest.push_back(k);
  std::stable_sort(rest.begin(), rest.end(), [&](std::size_t x, std::size_t y) {
    return problem.cameras[x].points.size() > problem.cameras[y].points.size();
  });
  order.insert(order.end(), rest.begin(), rest.end());
  std::size_t anchor = order.front();
  planar::PerspectivePlanarSolution start;
  std::vector<camera::CameraModel> unused;
  std::string why;
  bool found = false;
  for (const std::size_t cand : order) {
    const io::Observations alone = CameraObservations(problem.cameras[cand], intrinsics[cand]);
    const planar::PlanarProblemBuild build = planar::BuildPlanarProblem(alone);
    const std::string what = "camera '" + alone.cameras[0].id + "' alone: ";
    if (!build.ok) {
      why += what + build.message + "; ";
      continue;
    }
    const planar::PlanarResult window = planar::SolvePlanarWindow(build.problem, persp);
    summary->solve_ms += window.solve_time_ms;
    if (window.status == planar::PlanarMotionStatus::kNoRotation ||
        window.status == planar::PlanarMotionStatus::kStraightLineTranslation)  // shift-invariant (§D.2)
      return start_fail(TimeOffsetStatus::kOffsetsUnobservable,
                        what + planar::StatusName(window.status) + ": " + window.message);
    if (!window.ok() || !planar::ToPerspectiveSolution(window.solution, &start, &unused) ||
        start.angle.size() < MotionCurve::kWindow || !(window.rms_px <= options.max_anchor_rms_px)) {
      char b2[80];
      std::snprintf(b2, sizeof b2, " (RMS %.3g px)", window.rms_px);
      why += what + planar::StatusName(window.status) + b2 + "; ";
      continue;
    }
    anchor = cand;
    found = true;
    break;
  }
  if (!found) return start_fail(TimeOffsetStatus::kNoConvergence, "no camera alone gives the motion: " + why);
  const MotionCurve curve(start.utimes, start.angle, start.t, options.tangent_points);
  std::vector<double> offsets(K, 0.0);  // camera clock minus the anchor's, then minus the reference's
  const planar::PerspectiveCameraSolution anchor_camera = start.cameras[0];
  start.cameras.clear();
  st.cameras.resize(K);
  st.status = TimeOffsetStatus::kOk;
  char buf[240];
  for (std::size_t k = 0; k < K; ++k) {
    st.cameras[k].id = problem.cameras[k].id;
    if (k == anchor) {
      start.cameras.push_back(anchor_camera);
      continue;
    }
    const double range = (anchor == 0 ? 1.0 : 2.0) * options.max_offset_us;  // relative to the reference: max
    OffsetScan scan = ScanOffset(problem.cameras[k], intrinsics[k], curve, -range, range);
    if (!scan.ok) return start_fail(TimeOffsetStatus::kTooFewPoints, scan.message);
    offsets[k] = scan.offset_us;
    st.cameras[k].num_points = scan.num_points;
    scan.camera.id = problem.cameras[k].id;
    start.cameras.push_back(std::move(scan.camera));
    if (!(scan.contrast >= options.min_scan_contrast) && st.IsOk()) {
      std::snprintf(buf, sizeof buf,
                    "camera '%s': a shift of one frame raises its residual by %.3g of its spread only (< %.3g): the "
                    "motion is (nearly) invariant under time shifts (docs/math.md §D.2)",
                    st.cameras[k].id.c_str(), scan.contrast, options.min_scan_contrast);
      st.status = TimeOffsetStatus::kOffsetsUnobservable;
      st.message = buf;
    }
  }
  const double e0 = offsets[0];
  for (std::size_t k = 0; k < K; ++k) {
    offsets[k] -= e0;
    st.cameras[k].offset_us = offsets[k];
    if (st.IsOk() && std::abs(offsets[k]) >= options.max_offset_us) {
      std::snprintf(buf, sizeof buf, "camera '%s': offset %.1f us reaches the bound %.0f us", st.cameras[k].id.c_str(),
                    offsets[k], options.max_offset_us);
      st.status = TimeOffsetStatus::kOffsetOutOfRange;
      st.message = buf;
    }
  }
  summary->start_ms = st.total_ms = MsSince(t_start);
  if (!st.IsOk()) return start_fail(st.status, st.message);

  // 2. The joint adjustment from the start (motion on the anchor's clock).
  summary->anchor = static_cast<int>(anchor);
  RefineOffsetsInBundleAdjustment(problem, intrinsics, options, static_cast<int>(anchor), &start, &offsets, &res);
  summary->offsets_ms += res.total_ms;
  summary->rounds = 1;
  res.rounds = 1;
  res.start_ms = summary->start_ms;
  summary->total_ms = MsSince(t0);
  *offsets_out = offsets;
  *solution_out = std::move(start);
  return res.IsOk();
}

bool EstimatePerspectiveOffsets(const io::Observations& obs, const PerspectiveOffsetOptions& options,
                                const planar::PlanarPipelineOptions& solve,
                                PerspectiveOffsetSummary* summary, io::Observations* synchronised) {
  const auto t0 = Clock::now();
  *summary = PerspectiveOffsetSummary{};
  TimeOffsetSummary& res = summary->offsets;
  const TimeOffsetProblem problem = ProblemFromObservations(obs);  // throws for inconsistent observations
  const std::size_t K = problem.cameras.size();
  std::vector<camera::CameraModel> intrinsics;
  for (const auto& c : problem.cameras) {
    const auto it = solve.intrinsics.find(c.id);
    if (it == solve.intrinsics.end()) {
      res.status = TimeOffsetStatus::kInvalidInput;
      res.message = "camera '" + c.id + "' has no K";
      return false;
    }
    intrinsics.push_back(it->second);
  }
  planar::PlanarPipelineOptions persp = solve;
  persp.camera_model = planar::PlanarCameraModel::kPerspective;
  std::vector<double> offsets;
  planar::PerspectivePlanarSolution solution;
  std::vector<camera::CameraModel> unused;
  // 1.-2. The start and the adjustment on the anchor's clock.
  if (!EstimatePerspectiveOffsetsFromTracks(problem, intrinsics, options, solve, summary, &offsets, &solution)) {
    summary->total_ms = MsSince(t0);
    return false;
  }
  summary->max_change_over_std.push_back(0.0);
  std::size_t clock_camera = static_cast<std::size_t>(summary->anchor);  // the solution's clock
  // 3. Rounds of synchronise -> warm-started perspective solve -> adjustment on the reference's clock until the
  //    offsets stay put.
  for (int round = 1; round < options.max_rounds; ++round) {
    summary->rounds = round + 1;
    {
      const auto ts = Clock::now();
      const io::Observations sync = SynchroniseObservations(obs, offsets);
      const planar::PlanarProblemBuild b = planar::BuildPlanarProblem(sync);
      if (!b.ok) break;  // keep the last adjustment
      planar::PlanarPipelineOptions o = persp;
      if (clock_camera == 0) {  // the last solution's utimes are the reference's: a warm start
        std::vector<camera::CameraModel> in;
        for (const auto& c : solution.cameras) in.push_back(solve.intrinsics.at(c.id));
        o.refine = true;
        o.initial = planar::FromPerspectiveSolution(solution, in);
      }
      const planar::PlanarResult w = planar::SolvePlanarWindow(b.problem, o);
      summary->solve_ms += MsSince(ts);
      planar::PerspectivePlanarSolution next_solution;
      if (!w.ok() || !planar::ToPerspectiveSolution(w.solution, &next_solution, &unused)) break;
      solution = std::move(next_solution);
      clock_camera = 0;
    }
    std::vector<double> next = offsets;
    TimeOffsetSummary step;
    RefineOffsetsInBundleAdjustment(problem, intrinsics, options, static_cast<int>(clock_camera), &solution, &next,
                                    &step);
    summary->offsets_ms += step.total_ms;
    double change = 0.0;
    for (std::size_t k = 1; k < K && k < step.cameras.size(); ++k)
      change = std::max(change, std::abs(next[k] - offsets[k]) / std::max(step.cameras[k].std_us, 1e-3));
    summary->max_change_over_std.push_back(change);
    res = step;
    res.rounds = summary->rounds;
    if (!step.IsOk()) {
      summary->total_ms = MsSince(t0);
      return false;
    }
    offsets = next;
    if (change < options.stop_std_fraction) break;
  }
  res.start_ms = summary->start_ms;
  *synchronised = SynchroniseObservations(obs, offsets);
  summary->total_ms = res.total_ms = MsSince(t0);
  return true;
}

}  // namespace rigrecon::timesync
