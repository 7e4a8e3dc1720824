#include "refplane/refplane_refinement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Dense>

#include "common/check.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_weighting.h"

namespace rigrecon::refplane {

void RefineOptions::Check() const {
  if (max_iterations < 1) throw InputError("RefineOptions: max_iterations must be >= 1");
  if (!(function_tolerance > 0)) throw InputError("RefineOptions: function_tolerance must be > 0");
}

namespace {

using Mat34 = Eigen::Matrix<double, 3, 4>;

// r = y[0:2] / y[2] - x: the pixel residual of the homogeneous image point y against the observation x.
template <typename T>
bool ImageResidual(const T* y, const Eigen::Vector2d& x, T* r) {
  r[0] = y[0] / y[2] - T(x.x());
  r[1] = y[1] / y[2] - T(x.y());
  return true;
}

// Pixel residual of a projective camera (row-major 3x4) and a homogeneous point.
struct ProjectiveResidual {
  Eigen::Vector2d x;
  template <typename T>
  bool operator()(const T* p, const T* X, T* r) const {
    T y[3];
    for (int k = 0; k < 3; ++k) y[k] = p[4 * k] * X[0] + p[4 * k + 1] * X[1] + p[4 * k + 2] * X[2] + p[4 * k + 3] * X[3];
    return ImageResidual(y, x, r);
  }
};

// Pixel residual of the linear method's model: H (X_{0:3} - X_3 Q) with H fixed (keep_basis).
struct BasisResidual {
  Eigen::Vector2d x;
  Eigen::Matrix3d H;
  template <typename T>
  bool operator()(const T* q, const T* X, T* r) const {
    const T d[3] = {X[0] - X[3] * q[0], X[1] - X[3] * q[1], X[2] - X[3] * q[2]};
    T y[3];
    for (int k = 0; k < 3; ++k) y[k] = T(H(k, 0)) * d[0] + T(H(k, 1)) * d[1] + T(H(k, 2)) * d[2];
    return ImageResidual(y, x, r);
  }
};

// Pixel residual of a calibrated camera: K R(aa) (X - C).
struct MetricResidual {
  Eigen::Vector2d x;
  Eigen::Matrix3d K;
  template <typename T>
  bool operator()(const T* aa, const T* c, const T* X, T* r) const {
    const T d[3] = {X[0] - c[0], X[1] - c[1], X[2] - c[2]};
    T y[3];
    ceres::AngleAxisRotatePoint(aa, d, y);
    T z[3];
    for (int k = 0; k < 3; ++k) z[k] = T(K(k, 0)) * y[0] + T(K(k, 1)) * y[1] + T(K(k, 2)) * y[2];
    return ImageResidual(z, x, r);
  }
};

// Raw-pixel residual through a lens (docs/math.md §B.13): Inner (with its observation 0) gives the undistorted
// pixel x = K_lens xy; the residual is lens(xy) - uv, uv the observed raw pixel, so the adjustment is maximum
// likelihood in the camera's pixels.
template <typename Inner>
struct ThroughLens {
  Inner inner;
  camera::CameraModel lens;
  Eigen::Vector2d uv;
  template <typename T>
  bool Finish(const T* x, T* r) const {
    const T xy[2] = {(x[0] - T(lens.K[2])) / T(lens.K[0]), (x[1] - T(lens.K[3])) / T(lens.K[1])};
    T p[2];
    camera::NormalisedToPixel(lens, xy, p);
    r[0] = p[0] - T(uv.x());
    r[1] = p[1] - T(uv.y());
    return true;
  }
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    T x[2];
    return inner(a, b, x) && Finish(x, r);
  }
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    T x[2];
    return inner(a, b, c, x) && Finish(x, r);
  }
};

// The cost of one observation: in undistorted pixels, or through the view's lens when it has the raw pixel.
template <typename Inner, int... Sizes>
ceres::CostFunction* MakeCost(const Inner& inner, const View& in, const std::string& id) {
  auto raw = in.distorted_points.find(id);
  if (in.lens && raw != in.distorted_points.end()) {
    Inner zero = inner;
    zero.x = Eigen::Vector2d::Zero();
    return new ceres::AutoDiffCostFunction<ThroughLens<Inner>, 2, Sizes...>(
        new ThroughLens<Inner>{zero, *in.lens, raw->second});
  }
  return new ceres::AutoDiffCostFunction<Inner, 2, Sizes...>(new Inner(inner));
}

bool HasLens(const std::vector<View>& views) {
  return std::any_of(views.begin(), views.end(), [](const View& v) { return v.lens.has_value(); });
}

// The objective's RMS (px): raw pixels when a view has a lens (§B.13), else ReprojectionRms.
double ObjectiveRms(const RefPlaneResult& r, const std::vector<View>& views) {
  return HasLens(views) ? RawPixelRms(r, views) : ReprojectionRms(r, views);
}

}  // namespace

bool IsRefinable(const RefPlaneResult& r) {
  if (r.status != Status::kOk && r.status != Status::kIllConditioned && r.status != Status::kCriticalConfiguration)
    return false;
  if (r.views.size() < 2 || r.points.empty()) return false;
  for (const ViewResult& v : r.views)
    if (!v.P.allFinite() || !v.center.allFinite()) return false;
  for (const auto& [id, x] : r.points)
    if (!x.allFinite()) return false;
  for (const auto& [id, x] : r.plane_points)
    if (!x.allFinite()) return false;
  return true;
}

namespace {
// The status of a refined result (docs/math.md §B.11): the conditioning is the geometry's, the noise estimate
// the refined residual's when it was estimated.
void JudgeRefined(const RefineSummary& s, RefPlaneResult* r) {
  if (r->linear_status == Status::kCriticalConfiguration) {
    r->status = r->linear_status;
    r->message = r->linear_message;
    return;
  }
  if (!r->sigma_configured && s.rms_before_px > 0) {
    r->sigma_px *= s.rms_after_px / s.rms_before_px;
    r->predicted_error = r->predicted_error_linear * s.rms_after_px / s.rms_before_px;
  }
  std::ostringstream msg;
  if (s.outcome == RefineOutcome::kNotConverged) {
    r->status = Status::kNotConverged;
    msg << "refinement stopped after " << s.iterations << " iterations without converging (rms " << s.rms_before_px
        << " -> " << s.rms_after_px << " px)";
  } else if (!(r->predicted_error <= r->max_predicted_error)) {
    r->status = Status::kIllConditioned;
    msg << "after refinement: predicted 3-D error " << r->predicted_error << " of the scene > " << r->max_predicted_error
        << " (docs/math.md B.11, sigma " << r->sigma_px << " px)";
  } else {
    r->status = Status::kOk;
  }
  r->message = msg.str();
  if (r->status != r->linear_status) {
    std::ostringstream why;
    why << StatusName(r->linear_status) << " -> " << StatusName(r->status) << ": ";
    if (r->status == Status::kNotConverged) {
      why << "the refinement did not converge";
    } else {
      why << "the refined residual " << s.rms_after_px << " px (linear " << s.rms_before_px
          << " px) puts the predicted 3-D error at " << r->predicted_error << " (linear " << r->predicted_error_linear
          << ", limit " << r->max_predicted_error << ")";
    }
    r->status_change = why.str();
  }
}
}  // namespace

RefineSummary RefineRefPlane(const std::vector<View>& views, RefPlaneResult* result, const RefineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  RefineSummary s;
  if (result == nullptr) {
    s.message = "no result";
    return s;
  }
  s.status_before = s.status_after = result->status;
  result->refine_outcome = RefineOutcome::kNotRefinable;
  if (!IsRefinable(*result)) {
    s.message = std::string("nothing to refine: the linear result (") + result->status_name() +
                ") is not finite and complete";
    return s;
  }
  for (const ViewResult& v : result->views) {
    if (v.input_index < 0 || v.input_index >= static_cast<int>(views.size())) {
      s.message = "result does not match the views";
      return s;
    }
  }
  // From here on a Ceres failure or a worse RMS keeps the linear result: outcome kFailed / kWorse.
  s.outcome = result->refine_outcome = RefineOutcome::kFailed;
  s.rms_before_px = ObjectiveRms(*result, views);  // raw pixels with a lens (§B.13)
  const bool metric = result->frame_kind == FrameKind::kMetric;
  const bool keep_basis = !metric && options.keep_basis;
  const std::set<std::string> refs(result->reference.begin(), result->reference.end());
  ceres::Problem problem;
  std::map<std::string, Eigen::Vector4d> xh;  // projective: unit homogeneous; metric: (X, 1)
  for (const auto& [id, x] : result->points) xh[id] = metric ? x.homogeneous() : x.homogeneous().normalized();
  for (const auto& [id, x] : result->plane_points) xh[id] = (Eigen::Vector4d() << x, 0.0).finished().normalized();
  const int m = static_cast<int>(result->views.size());
  std::vector<Eigen::Matrix<double, 12, 1>> pp(m);         // projective cameras, row-major, unit norm
  std::vector<Eigen::Vector3d> aa(m), cc(m);               // metric: angle-axis of R, centre
  std::vector<Eigen::Matrix3d> kk(m);
  for (int j = 0; j < m; ++j) {
    const ViewResult& v = result->views[j];
    if (metric) {
      const View& in = views[v.input_index];
      if (!in.K) {
        s.message = "metric refinement needs K for every view";
        return s;
      }
      kk[j] = *in.K;
      Eigen::Matrix3d r = kk[j].inverse() * v.P.leftCols<3>();
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
      r = svd.matrixU() * svd.matrixV().transpose();
      if (r.determinant() < 0) r = -r;
      ceres::RotationMatrixToAngleAxis(r.data(), aa[j].data());  // column-major, as Eigen
      cc[j] = v.center;
    } else if (keep_basis) {
      cc[j] = v.center;
    } else {
      const Mat34 p = v.P / v.P.norm();
      for (int k = 0; k < 12; ++k) pp[j][k] = p(k / 4, k % 4);
    }
  }
  int residuals = 0;
  for (int j = 0; j < m; ++j) {
    const View& in = views[result->views[j].input_index];
    for (const auto& [id, x] : in.points) {
      auto it = xh.find(id);
      if (it == xh.end()) continue;
      if (keep_basis) {
        if (refs.count(id)) continue;  // reproduced exactly by H_j
        problem.AddResidualBlock(MakeCost<BasisResidual, 3, 4>(BasisResidual{x, result->views[j].H}, in, id), nullptr,
                                 cc[j].data(), it->second.data());
      } else if (metric) {
        if (it->second[3] == 0) continue;
        problem.AddResidualBlock(MakeCost<MetricResidual, 3, 3, 4>(MetricResidual{x, kk[j]}, in, id), nullptr,
                                 aa[j].data(), cc[j].data(), it->second.data());
      } else {
        problem.AddResidualBlock(MakeCost<ProjectiveResidual, 12, 4>(ProjectiveResidual{x}, in, id), nullptr,
                                 pp[j].data(), it->second.data());
      }
      ++residuals;
    }
  }
  if (residuals == 0) {
    s.message = "no observations to refine";
    return s;
  }
  const std::set<std::string> fixed(options.fixed_points.begin(), options.fixed_points.end());
  for (auto& [id, x] : xh) {
    if (!problem.HasParameterBlock(x.data())) continue;
    if (metric) {
      if (fixed.count(id)) {
        problem.SetParameterBlockConstant(x.data());
      } else {
        problem.SetManifold(x.data(), new ceres::SubsetManifold(4, {3}));  // W = 1 fixed
      }
    } else {
      problem.SetManifold(x.data(), new ceres::SphereManifold<4>());
      if (refs.count(id) && !options.refine_reference_points) problem.SetParameterBlockConstant(x.data());
    }
  }
  if (keep_basis && m >= 2 && problem.HasParameterBlock(cc[0].data()) && problem.HasParameterBlock(cc[1].data())) {
    // Gauge of the kept-basis model (P, Q -> mu P + t, mu Q + t): Q_0 fixed (t) and the largest coordinate of
    // Q_1 - Q_0 fixed (mu), so the normal equations are not singular.
    problem.SetParameterBlockConstant(cc[0].data());
    int k = 0;
    (cc[1] - cc[0]).cwiseAbs().maxCoeff(&k);
    problem.SetManifold(cc[1].data(), new ceres::SubsetManifold(3, {k}));
  }
  if (!metric && !keep_basis)
    for (int j = 0; j < m; ++j)
      if (problem.HasParameterBlock(pp[j].data())) problem.SetManifold(pp[j].data(), new ceres::SphereManifold<12>());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  s.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    s.message = "ceres: " + summary.message;
    result->status_change = "refinement failed (" + s.message + "): linear result kept";
    return s;
  }
  // Write back.
  RefPlaneResult out = *result;
  out.points.clear();
  out.plane_points.clear();
  for (const auto& [id, x] : xh) {
    if (!metric && std::abs(x[3]) <= 1e-12 * x.head<3>().norm()) {
      out.plane_points[id] = x.head<3>();
    } else {
      out.points[id] = x.head<3>() / x[3];
    }
  }
  for (int j = 0; j < m; ++j) {
    ViewResult& v = out.views[j];
    if (metric) {
      Eigen::Matrix3d r;
      ceres::AngleAxisToRotationMatrix(aa[j].data(), r.data());
      v.center = cc[j];
      v.P << kk[j] * r, -kk[j] * r * cc[j];
    } else if (keep_basis) {
      v.center = cc[j];
      v.P << v.H, -v.H * cc[j];
    } else {
      Mat34 p;
      for (int k = 0; k < 12; ++k) p(k / 4, k % 4) = pp[j][k];
      v.P = p;
      Eigen::JacobiSVD<Mat34> svd(p, Eigen::ComputeFullV);
      const Eigen::Vector4d c = svd.matrixV().col(3);
      v.center = c.head<3>() / c[3];
    }
  }
  out.refined = true;
  out.rms_px_before_refine = ReprojectionRms(*result, views);
  out.rms_px = ReprojectionRms(out, views);
  s.rms_after_px = ObjectiveRms(out, views);
  s.rms_all_px = HasLens(views) ? RawPixelRms(out, views, /*include_reference=*/true)
                                : ReprojectionRms(out, views, /*include_reference=*/true);
  if (!(s.rms_after_px <= s.rms_before_px * (1 + 1e-9) + 1e-12) && !options.refine_reference_points) {
    s.message = "refinement did not lower the RMS (" + std::to_string(s.rms_before_px) + " -> " +
                std::to_string(s.rms_after_px) + " px); linear result kept";
    s.outcome = result->refine_outcome = RefineOutcome::kWorse;
    result->status_change = s.message;
    s.rms_after_px = s.rms_before_px;
    s.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return s;
  }
  s.outcome = out.refine_outcome =
      summary.termination_type == ceres::CONVERGENCE ? RefineOutcome::kConverged : RefineOutcome::kNotConverged;
  JudgeRefined(s, &out);
  *result = std::move(out);
  s.status_after = result->status;
  s.ok = true;
  s.message = summary.BriefReport();
  s.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

double ReprojectionRms(const std::vector<Mat34>& P, const std::map<std::string, Eigen::Vector4d>& X,
                       const std::vector<View>& views, const std::vector<std::string>& only) {
  const std::set<std::string> sel(only.begin(), only.end());
  double sum = 0;
  int cnt = 0;
  for (size_t j = 0; j < views.size() && j < P.size(); ++j) {
    for (const auto& [id, x] : views[j].points) {
      auto it = X.find(id);
      if (it == X.end() || (!sel.empty() && !sel.count(id))) continue;
      sum += (Dehomogenize(P[j] * it->second) - x).squaredNorm();
      ++cnt;
    }
  }
  return cnt > 0 ? std::sqrt(sum / cnt) : 0.0;
}

SturmTriggsResult SturmTriggs(const std::vector<View>& views, const SturmTriggsOptions& o) {
  SturmTriggsResult out;
  const int m = static_cast<int>(views.size());
  if (m < 2) {
    out.message = "need >= 2 views";
    return out;
  }
  std::vector<std::string> ids;
  for (const auto& [id, x] : views[0].points) {
    bool all = true;
    for (const View& v : views) all = all && v.points.count(id);
    if (all) ids.push_back(id);
  }
  const int n = static_cast<int>(ids.size());
  if (n < 6) {
    out.message = "need >= 6 points seen in every view";
    return out;
  }
  std::vector<Eigen::Matrix3d> t(m);
  Eigen::MatrixXd x(3 * m, n);  // unit normalised homogeneous image points
  for (int j = 0; j < m; ++j) {
    std::vector<Eigen::Vector2d> pts;
    for (const auto& id : ids) pts.push_back(views[j].points.at(id));
    t[j] = HartleyNormalization(pts);
    for (int i = 0; i < n; ++i) x.block<3, 1>(3 * j, i) = (t[j] * pts[i].homogeneous()).normalized();
  }
  Eigen::MatrixXd lam = Eigen::MatrixXd::Ones(m, n);
  double prev = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd p4, x4;
  auto rms_of = [&](const Eigen::MatrixXd& pm, const Eigen::MatrixXd& xm) {
    double sum = 0;
    for (int j = 0; j < m; ++j) {
      const Eigen::MatrixXd pj = t[j].inverse() * pm.middleRows<3>(3 * j);
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d y = pj * xm.col(i);
        sum += (y.head<2>() / y[2] - views[j].points.at(ids[i])).squaredNorm();
      }
    }
    return std::sqrt(sum / (m * n));
  };
  int it = 0;
  for (it = 1; it <= o.max_iterations; ++it) {
    // Balance: 3 sweeps of unit rows (per view) and unit columns (per point) of [lam x].
    for (int sweep = 0; sweep < 3; ++sweep) {
      for (int j = 0; j < m; ++j) {
        double s = 0;
        for (int i = 0; i < n; ++i) s += lam(j, i) * lam(j, i);  // |x| = 1
        lam.row(j) /= std::sqrt(s / n);
      }
      for (int i = 0; i < n; ++i) {
        const double s = lam.col(i).norm();
        lam.col(i) /= s / std::sqrt(static_cast<double>(m));
      }
    }
    Eigen::MatrixXd w(3 * m, n);
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < n; ++i) w.block<3, 1>(3 * j, i) = lam(j, i) * x.block<3, 1>(3 * j, i);
    Eigen::BDCSVD<Eigen::MatrixXd> svd(w, Eigen::ComputeThinU | Eigen::ComputeThinV);
    p4 = svd.matrixU().leftCols<4>() * svd.singularValues().head<4>().asDiagonal();
    x4 = svd.matrixV().leftCols<4>().transpose();
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d y = p4.middleRows<3>(3 * j) * x4.col(i);
        lam(j, i) = o.update_third ? y[2] : x.block<3, 1>(3 * j, i).dot(y);
      }
    }
    const double rms = rms_of(p4, x4);
    if (std::abs(prev - rms) <= o.tolerance * std::max(rms, 1e-300)) {
      prev = rms;
      break;
    }
    prev = rms;
  }
  out.iterations = std::min(it, o.max_iterations);
  for (int j = 0; j < m; ++j) out.P.push_back(t[j].inverse() * p4.middleRows<3>(3 * j));
  for (int i = 0; i < n; ++i) out.X[ids[i]] = x4.col(i);
  out.rms_px = prev;
  out.ok = std::isfinite(prev);
  if (!out.ok) out.message = "non-finite result";
  return out;
}

}  // namespace rigrecon::refplane
