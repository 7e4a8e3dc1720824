#include "planar/planar_refine.h"

#include <chrono>
#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "common/check.h"

namespace rigrecon::planar {
namespace {

// Residual of one image point: P[:, :3] (R(e3, alpha) s + (t, 0)) + P[:, 3] - x (MATH A.0), with the scaled
// orthographic camera P[:, :3] = rho * (first two rows of R(omega)), P[:, 3] = b; camera block
// (omega (3, angle-axis), log rho, b (2)).
struct AffineReprojection {
  AffineReprojection(double u, double v) : u_(u), v_(v) {}
  template <typename T>
  bool operator()(const T* alpha, const T* t, const T* cam, const T* s, T* r) const {
    using std::cos;
    using std::exp;
    using std::sin;
    T R[9];  // column-major
    ceres::AngleAxisToRotationMatrix(cam, R);
    const T rho = exp(cam[3]);
    const T P[8] = {rho * R[0], rho * R[3], rho * R[6], cam[4], rho * R[1], rho * R[4], rho * R[7], cam[5]};
    const T c = cos(alpha[0]), sn = sin(alpha[0]);
    const T X = c * s[0] - sn * s[1] + t[0];
    const T Y = sn * s[0] + c * s[1] + t[1];
    const T Z = s[2];
    r[0] = P[0] * X + P[1] * Y + P[2] * Z + P[3] - u_;
    r[1] = P[4] * X + P[5] * Y + P[6] * Z + P[7] - v_;
    return true;
  }
  double u_, v_;
};

}  // namespace

void PlanarRefineOptions::Check() const {
  if (max_iterations < 1) throw InputError("PlanarRefineOptions: max_iterations must be >= 1");
  if (!(function_tolerance > 0) || !(parameter_tolerance > 0))
    throw InputError("PlanarRefineOptions: tolerances must be > 0");
  if (num_threads < 1) throw InputError("PlanarRefineOptions: num_threads must be >= 1");
}

bool RefinePlanarMotion(const PlanarMotionProblem& problem, const PlanarRefineOptions& options,
                        PlanarMotionSolution* solution, PlanarRefineSummary* summary) {
  const auto t0 = std::chrono::steady_clock::now();
  *summary = PlanarRefineSummary();
  const std::size_t K = problem.cameras.size();
  const Eigen::Index F = static_cast<Eigen::Index>(problem.utimes.size());
  bool layout_ok = solution->cameras.size() == K && solution->angle.size() == F && solution->t.cols() == F;
  for (std::size_t k = 0; layout_ok && k < K; ++k)
    layout_ok = solution->cameras[k].points.cols() * 2 == problem.cameras[k].W.cols() &&
                problem.cameras[k].W.rows() == F;
  if (!layout_ok || F < 1) {
    summary->message = "solution does not match the problem's layout";
    return false;
  }
  summary->initial_rms_px = ReprojectionRms(problem, *solution);

  // Parameter blocks (copied so that a failed solve leaves `solution` untouched).
  std::vector<double> alpha(static_cast<std::size_t>(F));
  std::vector<std::array<double, 2>> t(static_cast<std::size_t>(F));
  for (Eigen::Index f = 0; f < F; ++f) {
    alpha[static_cast<std::size_t>(f)] = solution->angle[f];
    t[static_cast<std::size_t>(f)] = {solution->t(0, f), solution->t(1, f)};
  }
  std::vector<std::array<double, 6>> P(K);
  std::vector<std::vector<std::array<double, 3>>> S(K);
  for (std::size_t k = 0; k < K; ++k) {
    const auto& c = solution->cameras[k];
    // Nearest scaled-orthographic camera: C = rho [r1; r2], R = [r1; r2; r1 x r2] by SVD of C.
    Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(c.P.leftCols<3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double rho = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
    if (!(rho > 0.0)) {
      summary->message = "camera with zero scale";
      return false;
    }
    Eigen::Matrix3d R;
    R.topRows<2>() = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
    R.row(2) = R.row(0).cross(R.row(1));
    double aa[3];
    ceres::RotationMatrixToAngleAxis(R.data(), aa);  // column-major
    P[k] = {aa[0], aa[1], aa[2], std::log(rho), c.P(0, 3), c.P(1, 3)};
    S[k].resize(static_cast<std::size_t>(c.points.cols()));
    for (Eigen::Index n = 0; n < c.points.cols(); ++n)
      S[k][static_cast<std::size_t>(n)] = {c.points(0, n), c.points(1, n), c.points(2, n)};
  }

  ceres::Problem::Options po;
  ceres::Problem cp(po);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t k = 0; k < K; ++k) {
    const Eigen::MatrixXd& W = problem.cameras[k].W;
    for (std::size_t n = 0; n < S[k].size(); ++n) {
      for (Eigen::Index f = 0; f < F; ++f) {
        auto* cost = new ceres::AutoDiffCostFunction<AffineReprojection, 2, 1, 2, 6, 3>(
            new AffineReprojection(W(f, static_cast<Eigen::Index>(2 * n)), W(f, static_cast<Eigen::Index>(2 * n + 1))));
        cp.AddResidualBlock(cost, nullptr, &alpha[static_cast<std::size_t>(f)], t[static_cast<std::size_t>(f)].data(),
                            P[k].data(), S[k][n].data());
      }
      ordering->AddElementToGroup(S[k][n].data(), 0);
    }
    ordering->AddElementToGroup(P[k].data(), 1);
  }
  for (Eigen::Index f = 0; f < F; ++f) {
    ordering->AddElementToGroup(&alpha[static_cast<std::size_t>(f)], 1);
    ordering->AddElementToGroup(t[static_cast<std::size_t>(f)].data(), 1);
  }
  cp.SetParameterBlockConstant(&alpha[0]);
  cp.SetParameterBlockConstant(t[0].data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.gradient_tolerance = 1e-14;
  so.num_threads = options.num_threads;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary cs;
  ceres::Solve(so, &cp, &cs);
  summary->message = cs.BriefReport();
  summary->iterations = static_cast<int>(cs.iterations.size());
  if (!cs.IsSolutionUsable()) {
    summary->final_rms_px = summary->initial_rms_px;
    summary->time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return false;
  }

  for (Eigen::Index f = 0; f < F; ++f) {
    solution->angle[f] = std::remainder(alpha[static_cast<std::size_t>(f)], 2.0 * M_PI);
    solution->t.col(f) = Eigen::Vector2d(t[static_cast<std::size_t>(f)][0], t[static_cast<std::size_t>(f)][1]);
  }
  for (std::size_t k = 0; k < K; ++k) {
    auto& c = solution->cameras[k];
    Eigen::Matrix3d R;  // column-major, as ceres writes it
    ceres::AngleAxisToRotationMatrix(P[k].data(), R.data());
    c.rho = std::exp(P[k][3]);
    c.P.leftCols<3>() = c.rho * R.topRows<2>();
    c.P.col(3) = Eigen::Vector2d(P[k][4], P[k][5]);
    for (Eigen::Index n = 0; n < c.points.cols(); ++n)
      for (int i = 0; i < 3; ++i) c.points(i, n) = S[k][static_cast<std::size_t>(n)][static_cast<std::size_t>(i)];
    // Equal-height convention again (gauge, MATH A.8): centroid height 0, b absorbs the shift.
    const double zbar = c.points.row(2).mean();
    c.points.row(2).array() -= zbar;
    c.P.col(3) += c.P.col(2) * zbar;
  }
  summary->final_rms_px = ReprojectionRms(problem, *solution);
  summary->success = true;
  summary->time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace rigrecon::planar
