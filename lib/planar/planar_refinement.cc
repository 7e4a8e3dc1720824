#include "planar/planar_refinement.h"

#include <chrono>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "common/check.h"
#include "linalg/linalg.h"
#include "planar/planar_refinement_cost.h"

namespace rigrecon::planar {

void PlanarRefineOptions::Check() const {
  if (max_iterations < 1) throw InputError("PlanarRefineOptions: max_iterations must be >= 1");
  if (!(function_tolerance > 0) || !(parameter_tolerance > 0))
    throw InputError("PlanarRefineOptions: tolerances must be > 0");
  if (num_threads < 1) throw InputError("PlanarRefineOptions: num_threads must be >= 1");
  if (!(max_time_ms >= 0.0)) throw InputError("PlanarRefineOptions: max_time_ms must be >= 0");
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
  // One pose block (alpha, t1, t2) per frame.
  std::vector<std::array<double, 3>> pose(static_cast<std::size_t>(F));
  for (Eigen::Index f = 0; f < F; ++f) {
    pose[static_cast<std::size_t>(f)] = {solution->angle[f], solution->t(0, f), solution->t(1, f)};
  }
  std::vector<std::array<double, 6>> P(K);
  std::vector<std::vector<std::array<double, 3>>> S(K);
  for (std::size_t k = 0; k < K; ++k) {
    const auto& c = solution->cameras[k];
    // Nearest scaled-orthographic camera: C = rho [r1; r2], R = [r1; r2; r1 x r2] by SVD of C.
    const linalg::Svd svd = linalg::JacobiSvd(c.P.leftCols<3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double rho = 0.5 * (svd.singular_values[0] + svd.singular_values[1]);
    if (!(rho > 0.0)) {
      summary->message = "camera with zero scale";
      return false;
    }
    Eigen::Matrix3d R;
    R.topRows<2>() = svd.U * svd.V.leftCols<2>().transpose();
    R.row(2) = R.row(0).cross(R.row(1));
    double aa[3];
    ceres::RotationMatrixToAngleAxis(R.data(), aa);  // column-major
    P[k] = {aa[0], aa[1], aa[2], std::log(rho), c.P(0, 3), c.P(1, 3)};
    S[k].resize(static_cast<std::size_t>(c.points.cols()));
    for (Eigen::Index n = 0; n < c.points.cols(); ++n)
      S[k][static_cast<std::size_t>(n)] = {c.points(0, n), c.points(1, n), c.points(2, n)};
  }

  // Schur elimination of the frame poses (group 0): every residual touches exactly one pose, and the reduced
  // system (cameras 6K + points 3N) does not grow with the window length. Eliminating the points instead makes
  // every point's chunk couple all 2F frame blocks (measured: 3x slower at F = 60, 14x at F = 300).
  // Camera k: P[k] = (omega (3), log rho, b (2)), two parameter blocks of 3.
  std::vector<internal::CameraRotation> rotations(K);
  std::vector<const double*> omegas;
  for (std::size_t k = 0; k < K; ++k) omegas.push_back(P[k].data());
  internal::CameraRotationCallback callback(&rotations, omegas);
  ceres::Problem::Options po;
  po.evaluation_callback = &callback;
  ceres::Problem cp(po);
  // Schur elimination: the points (3 each, touching F poses and one camera) or the poses (3 each, touching every
  // point) form group 0, whichever gives the smaller Schur complement work N (F + 2)^2 against F (N + 2K)^2 (a
  // chunk's outer products dominate; measured: 60 frames x 80 points 3x faster than the original 1-D/2-D/6-D
  // blocks, 300 frames 7x).
  std::size_t N = 0;
  for (std::size_t k = 0; k < K; ++k) N += S[k].size();
  const double Fd = static_cast<double>(F), Nd = static_cast<double>(N), Kd = static_cast<double>(K);
  const bool eliminate_points = Nd * (Fd + 2) * (Fd + 2) <= Fd * (Nd + 2 * Kd) * (Nd + 2 * Kd);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t k = 0; k < K; ++k) {
    const Eigen::MatrixXd& W = problem.cameras[k].W;
    for (std::size_t n = 0; n < S[k].size(); ++n) {
      for (Eigen::Index f = 0; f < F; ++f) {
        auto* cost = new internal::AnalyticAffineReprojection(W(f, static_cast<Eigen::Index>(2 * n)),
                                                              W(f, static_cast<Eigen::Index>(2 * n + 1)), &rotations[k]);
        cp.AddResidualBlock(cost, nullptr, pose[static_cast<std::size_t>(f)].data(), P[k].data(), P[k].data() + 3,
                            S[k][n].data());
      }
      ordering->AddElementToGroup(S[k][n].data(), eliminate_points ? 0 : 1);
    }
    ordering->AddElementToGroup(P[k].data(), 1);
    ordering->AddElementToGroup(P[k].data() + 3, 1);
  }
  for (Eigen::Index f = 0; f < F; ++f) ordering->AddElementToGroup(pose[static_cast<std::size_t>(f)].data(), eliminate_points ? 1 : 0);
  cp.SetParameterBlockConstant(pose[0].data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.gradient_tolerance = 1e-14;
  so.num_threads = options.num_threads;
  if (options.max_time_ms > 0.0) so.max_solver_time_in_seconds = options.max_time_ms * 1e-3;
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
    const auto& p = pose[static_cast<std::size_t>(f)];
    solution->angle[f] = std::remainder(p[0], 2.0 * M_PI);
    solution->t.col(f) = Eigen::Vector2d(p[1], p[2]);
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
