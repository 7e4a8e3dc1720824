#include "planar/perspective_solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <span>
#include <sstream>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "common/check.h"
#include "planar/perspective_eval.h"
#include "planar/perspective_projection.h"
#include "planar/perspective_tag_start.h"

namespace rigrecon::planar {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// Residual of one observation (docs/math.md §D.1), pixels:
//   X = R(e3, alpha) s + (t, 0);  X_c = R0 Exp(dw) (X - C);  r = K distort(X_c[0:2] / X_c[2]) - u.
// Parameter blocks: pose (alpha, t1, t2) of the frame, dw (3, rotation increment in rig coordinates, right of the
// camera's reference rotation R0 = R_camera_rig at the start: no angle-axis singularity), C (3, camera centre in
// the rig frame), s (3, object point). A point at or behind the camera makes the evaluation fail, so
// Levenberg-Marquardt never steps through the image plane (cheirality).

constexpr std::string_view kMetres = "m", kArbitrary = "arbitrary";

// The parameters of a bundle adjustment, copied out of / back into a solution.
// Every parameter block lives in one buffer, in a fixed order (poses, then every camera's dw, then every C, then
// the points camera by camera), so that Ceres' ordering groups — sets of double*, iterated by address — list
// the blocks in that order whatever the heap looked like: the elimination order, and so every bit of the
// solution, is the same in every run (a --replay is bit-identical, docs/architecture.md). Move-only: the spans
// point into `blocks`.
struct BaState {
  using Block = std::array<double, 3>;
  std::vector<Block> blocks;
  std::span<Block> pose;                    // F
  std::vector<Eigen::Matrix3d> R0;          // K
  std::span<Block> dw, C;                   // K
  std::vector<std::span<Block>> S;          // K x N_k

  BaState() = default;
  BaState(BaState&&) = default;             // a moved vector keeps its buffer: the spans stay valid
  BaState(const BaState&) = delete;
  BaState& operator=(const BaState&) = delete;
};

BaState ToState(const PerspectivePlanarSolution& sol) {
  BaState st;
  const std::size_t F = static_cast<std::size_t>(sol.angle.size()), K = sol.cameras.size();
  std::size_t total = F + 2 * K;
  for (const auto& c : sol.cameras) total += static_cast<std::size_t>(c.points.cols());
  st.blocks.resize(total);
  std::size_t next = 0;
  const auto take = [&](std::size_t n) {
    std::span<BaState::Block> out(st.blocks.data() + next, n);
    next += n;
    return out;
  };
  st.pose = take(F);
  st.dw = take(K);
  st.C = take(K);
  for (std::size_t f = 0; f < F; ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    st.pose[f] = {sol.angle[fi], sol.t(0, fi), sol.t(1, fi)};
  }
  for (std::size_t k = 0; k < K; ++k) {
    const auto& c = sol.cameras[k];
    const Eigen::Matrix3d R = c.T_camera_rig.topLeftCorner<3, 3>();
    const Eigen::Vector3d C = -R.transpose() * c.T_camera_rig.topRightCorner<3, 1>();
    st.R0.push_back(R);
    st.dw[k] = {0.0, 0.0, 0.0};
    st.C[k] = {C.x(), C.y(), C.z()};
    std::span<BaState::Block> pts = take(static_cast<std::size_t>(c.points.cols()));
    for (Eigen::Index n = 0; n < c.points.cols(); ++n)
      pts[static_cast<std::size_t>(n)] = {c.points(0, n), c.points(1, n), c.points(2, n)};
    st.S.push_back(pts);
  }
  return st;
}

void FromState(const BaState& st, PerspectivePlanarSolution* sol) {
  for (std::size_t f = 0; f < st.pose.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    sol->angle[fi] = std::remainder(st.pose[f][0], 2.0 * M_PI);
    sol->t.col(fi) = Eigen::Vector2d(st.pose[f][1], st.pose[f][2]);
  }
  for (std::size_t k = 0; k < sol->cameras.size(); ++k) {
    Eigen::Matrix3d E;
    ceres::AngleAxisToRotationMatrix(st.dw[k].data(), E.data());  // column-major, as Eigen stores it
    const Eigen::Matrix3d R = st.R0[k] * E;
    const Eigen::Vector3d C(st.C[k][0], st.C[k][1], st.C[k][2]);
    auto& c = sol->cameras[k];
    c.T_camera_rig.setIdentity();
    c.T_camera_rig.topLeftCorner<3, 3>() = R;
    c.T_camera_rig.topRightCorner<3, 1>() = -R * C;
    for (std::size_t n = 0; n < st.S[k].size(); ++n)
      for (int i = 0; i < 3; ++i) c.points(i, static_cast<Eigen::Index>(n)) = st.S[k][n][static_cast<std::size_t>(i)];
  }
}

bool LayoutMatches(const PerspectivePlanarProblem& p, const PerspectivePlanarSolution& s) {
  const auto& obs = p.observations;
  const Eigen::Index F = static_cast<Eigen::Index>(obs.utimes.size());
  if (s.cameras.size() != obs.cameras.size() || p.intrinsics.size() != obs.cameras.size()) return false;
  if (s.angle.size() != F || s.t.cols() != F || F < 1) return false;
  for (std::size_t k = 0; k < obs.cameras.size(); ++k)
    if (obs.cameras[k].W.rows() != F || s.cameras[k].points.cols() * 2 != obs.cameras[k].W.cols()) return false;
  return true;
}

}  // namespace

void PerspectivePlanarOptions::Check() const {
  auto bad = [](const std::string& m) { throw InputError("PerspectivePlanarOptions: " + m); };
  if (max_iterations < 1) bad("max_iterations must be >= 1");
  if (start_iterations < 1) bad("start_iterations must be >= 1");
  if (!(function_tolerance > 0) || !(parameter_tolerance > 0)) bad("tolerances must be > 0");
  if (num_threads < 1) bad("num_threads must be >= 1");
  if (!(max_time_ms >= 0.0) || !std::isfinite(max_time_ms)) bad("max_time_ms must be >= 0");
  if (!(min_rotation_rad >= 0.0) || !std::isfinite(min_rotation_rad)) bad("min_rotation_rad must be >= 0");
  if (!(min_free_translation >= 0.0 && min_free_translation < 1.0)) bad("min_free_translation must be in [0, 1)");
}

std::string PerspectivePlanarSummary::BriefReport() const {
  std::ostringstream os;
  os << "perspective planar: " << StatusName(status) << ", F=" << num_frames << " K=" << num_cameras
     << " N=" << num_points << ", RMS " << rms_px << " px (start " << initial_rms_px << " px, start " << best_start
     << " of " << starts_tried << (best_start >= 0 && best_start == tag_start ? ": tag poses" : "") << ", "
     << starts_converged << " converged), " << iterations << " iterations, "
     << total_ms << " ms";
  if (!message.empty()) os << ": " << message;
  return os.str();
}

Eigen::MatrixXd ReprojectPerspectiveCamera(const PerspectivePlanarSolution& sol, const camera::CameraModel& intr,
                                           int camera_index) {
  const auto& c = sol.cameras[static_cast<std::size_t>(camera_index)];
  const Eigen::Index F = sol.angle.size();
  Eigen::MatrixXd W(F, 2 * c.points.cols());
  const Eigen::Matrix3d R = c.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d tc = c.T_camera_rig.topRightCorner<3, 1>();
  for (Eigen::Index f = 0; f < F; ++f) {
    for (Eigen::Index n = 0; n < c.points.cols(); ++n) {
      const Eigen::Vector3d Xc = R * sol.ObjectToAxisFrame(f, c.points.col(n)) + tc;
      double uv[2];
      camera::ProjectToPixel(intr, Xc.data(), uv);
      W(f, 2 * n) = uv[0];
      W(f, 2 * n + 1) = uv[1];
    }
  }
  return W;
}

double PerspectiveReprojectionRms(const PerspectivePlanarProblem& problem, const PerspectivePlanarSolution& sol) {
  PixelRms rms;
  for (std::size_t k = 0; k < problem.observations.cameras.size(); ++k) {
    rms.Add(ReprojectPerspectiveCamera(sol, problem.intrinsics[k], static_cast<int>(k)),
            problem.observations.cameras[k].W);
  }
  return rms.Rms();
}

namespace {
double CameraMinimumDepth(const PerspectivePlanarSolution& sol, std::size_t k) {
  double m = std::numeric_limits<double>::infinity();
  const auto& c = sol.cameras[k];
  const Eigen::RowVector3d r3 = c.T_camera_rig.block<1, 3>(2, 0);
  const double t3 = c.T_camera_rig(2, 3);
  for (Eigen::Index f = 0; f < sol.angle.size(); ++f) {
    for (Eigen::Index n = 0; n < c.points.cols(); ++n) {
      m = std::min(m, r3.dot(sol.ObjectToAxisFrame(f, c.points.col(n))) + t3);
    }
  }
  return m;
}
}  // namespace

double MinimumDepth(const PerspectivePlanarSolution& sol) {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < sol.cameras.size(); ++k) m = std::min(m, CameraMinimumDepth(sol, k));
  return m;
}

void ApplyPerspectiveGauge(double tag_size, PerspectivePlanarSolution* sol, double* edge_residual) {
  const Eigen::Index F = sol->angle.size();
  if (edge_residual != nullptr) *edge_residual = 0.0;
  if (F < 1) return;
  auto move_camera = [](PerspectiveCameraSolution* c, const Eigen::Vector3d& d) {  // rig points X' = X - d
    c->T_camera_rig.topRightCorner<3, 1>() += c->T_camera_rig.topLeftCorner<3, 3>() * d;
  };
  // 1. Object frame = rig frame at frame 0: s' = R(alpha_0) s + t_0, alpha' = alpha - alpha_0,
  //    t'_f = t_f - R(alpha'_f) t_0.
  const double a0 = sol->angle[0];
  const Eigen::Vector2d t0 = sol->t.col(0);
  for (Eigen::Index f = 0; f < F; ++f) {
    sol->angle[f] = std::remainder(sol->angle[f] - a0, 2.0 * M_PI);
    sol->t.col(f) -= PlanarRotation(sol->angle[f]) * t0;
  }
  const Eigen::Matrix2d R0 = PlanarRotation(a0);
  for (auto& c : sol->cameras)
    for (Eigen::Index n = 0; n < c.points.cols(); ++n)
      c.points.col(n).head<2>() = R0 * c.points.col(n).head<2>() + t0;
  // 2. Rig origin at the planar centroid d of all points: s' = s - d, t'_f = t_f + R(alpha_f) d - d, X' = X - d.
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  Eigen::Index count = 0;
  for (const auto& c : sol->cameras) {
    d += c.points.topRows<2>().rowwise().sum();
    count += c.points.cols();
  }
  if (count > 0) d /= static_cast<double>(count);
  for (Eigen::Index f = 0; f < F; ++f) sol->t.col(f) += PlanarRotation(sol->angle[f]) * d - d;
  for (auto& c : sol->cameras) {
    c.points.topRows<2>().colwise() -= d;
    move_camera(&c, Eigen::Vector3d(d.x(), d.y(), 0.0));
    // 3. Height 0 at the camera's own point centroid (camera and its points move together along the axis).
    if (c.points.cols() > 0) {
      const double zbar = c.points.row(2).mean();
      c.points.row(2).array() -= zbar;
      move_camera(&c, Eigen::Vector3d(0.0, 0.0, zbar));
    }
  }
  // 4. Axis sign (a -> -a is the rotation Rx(pi) of the rig and object frames: X' = Rx X, s' = Rx s,
  //    alpha' = -alpha, t' = (t1, -t2), R_camera_rig' = R_camera_rig Rx^T): camera 0 above its points, or, when it
  //    views along the plane, the axis up in its image.
  if (!sol->cameras.empty()) {
    const auto& c0 = sol->cameras[0];
    const Eigen::Matrix3d R = c0.T_camera_rig.topLeftCorner<3, 3>();
    const Eigen::Vector3d C = -R.transpose() * c0.T_camera_rig.topRightCorner<3, 1>();
    const double up = std::abs(C.z()) > 0.05 * C.head<2>().norm() ? C.z() : -R(1, 2);
    if (up < 0.0) {
      const Eigen::Matrix3d Rx = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
      sol->angle = -sol->angle;
      sol->t.row(1) *= -1.0;
      for (auto& c : sol->cameras) {
        c.points = Rx * c.points;
        c.T_camera_rig.topLeftCorner<3, 3>() = c.T_camera_rig.topLeftCorner<3, 3>() * Rx;
      }
    }
  }
  // 5. Rig x axis along camera 0's optical axis projected onto the plane (its image x axis when it looks along
  //    the axis): X' = Rz(psi) X, s' = Rz(psi) s, t' = R(psi) t, R_camera_rig' = R_camera_rig Rz(psi)^T.
  if (!sol->cameras.empty()) {
    const Eigen::Matrix3d R = sol->cameras[0].T_camera_rig.topLeftCorner<3, 3>();
    Eigen::Vector2d v = R.row(2).head<2>().transpose();
    if (v.norm() < 1e-6) v = R.row(0).head<2>().transpose();
    const double psi = -std::atan2(v.y(), v.x());
    const Eigen::Matrix3d Rz = RotationAboutZ(psi);
    for (Eigen::Index f = 0; f < F; ++f) sol->t.col(f) = PlanarRotation(psi) * sol->t.col(f);
    for (auto& c : sol->cameras) {
      c.points = Rz * c.points;
      c.T_camera_rig.topLeftCorner<3, 3>() = c.T_camera_rig.topLeftCorner<3, 3>() * Rz.transpose();
    }
  }
  // 6. Scale: tag edges (metres) or mean camera distance 1.
  double lambda = 0.0;
  double num = 0.0, den = 0.0;
  std::vector<std::pair<double, double>> edges;  // (estimated length, true length)
  if (tag_size > 0.0) {
    for (const auto& c : sol->cameras) {
      std::map<std::string, std::array<Eigen::Index, 4>> tags;
      for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
        std::string tag;
        int k = 0;
        if (!ParseTagCorner(c.point_ids[n], &tag, &k)) continue;
        auto it = tags.emplace(tag, std::array<Eigen::Index, 4>{-1, -1, -1, -1}).first;
        it->second[static_cast<std::size_t>(k)] = static_cast<Eigen::Index>(n);
      }
      for (const auto& [tag, idx] : tags)
        for (int i = 0; i < 4; ++i)
          for (int j = i + 1; j < 4; ++j) {
            if (idx[static_cast<std::size_t>(i)] < 0 || idx[static_cast<std::size_t>(j)] < 0) continue;
            const double L = (j - i == 2) ? std::sqrt(2.0) * tag_size : tag_size;  // diagonal or edge
            const double l = (c.points.col(idx[static_cast<std::size_t>(i)]) - c.points.col(idx[static_cast<std::size_t>(j)])).norm();
            edges.emplace_back(l, L);
            num += l * L;
            den += l * l;
          }
    }
  }
  if (den > 0.0) {
    lambda = num / den;
    sol->units = std::string(kMetres);
    if (edge_residual != nullptr) {
      double r2 = 0.0;
      for (const auto& [l, L] : edges) r2 += std::pow((lambda * l - L) / L, 2);
      *edge_residual = std::sqrt(r2 / static_cast<double>(edges.size()));
    }
  } else {
    double mean_distance = 0.0;
    for (const auto& c : sol->cameras)
      mean_distance += (c.T_camera_rig.topLeftCorner<3, 3>().transpose() * c.T_camera_rig.topRightCorner<3, 1>()).norm();
    mean_distance /= std::max<std::size_t>(sol->cameras.size(), 1);
    lambda = mean_distance > 0.0 ? 1.0 / mean_distance : 1.0;
    sol->units = std::string(kArbitrary);
  }
  sol->t *= lambda;
  for (auto& c : sol->cameras) {
    c.points *= lambda;
    c.T_camera_rig.topRightCorner<3, 1>() *= lambda;
  }
  sol->axis = Eigen::Vector3d::UnitZ();
  sol->plane_basis << 1, 0, 0, 1, 0, 0;
}

namespace {

// One coordinate of a parameter block held at its starting value: r = kGaugeWeight (x[i] - x0). The gauge
// directions leave the reprojection cost unchanged, so at the optimum the residual is zero and the solution is the
// one a SubsetManifold holding x[i] constant gives (docs/math.md §D.1 "Gauge in the solver"). Unlike the
// manifold, every block keeps its 3-dimensional tangent: Ceres' Schur eliminator then runs its fixed-size
// <2, 3, 3> kernels instead of the dynamic ones, and the row of this residual touches no eliminated block.
class HeldCoordinate final : public ceres::SizedCostFunction<1, 3> {
 public:
  HeldCoordinate(int index, double value) : index_(index), value_(value) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    residuals[0] = kGaugeWeight * (parameters[0][index_] - value_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < 3; ++i) jacobians[0][i] = i == index_ ? kGaugeWeight : 0.0;
    }
    return true;
  }

 private:
  // px per parameter unit: any positive weight gives the same optimum; this one keeps the held coordinate's
  // column comparable with the reprojection columns after Ceres' Jacobi scaling.
  static constexpr double kGaugeWeight = 1e6;
  int index_;
  double value_;
};

void HoldCoordinate(ceres::Problem* cp, double* block, int index) {
  cp->AddResidualBlock(new HeldCoordinate(index, block[index]), nullptr, block);
}

// The gauge, held explicitly (docs/math.md §D.1): frame 0's pose (object frame relative to the rig frame);
// camera 0's centre (rig origin, and camera 0's height) and its rotation about the axis (rig yaw); every other
// camera's height; the scale by one translation coordinate: of the frame farthest from frame 0 or, when the frame
// poses are the blocks Schur elimination removes (`eliminated_poses`), of the camera centre farthest from camera
// 0's in the plane (a one-row residual on an eliminated block would break the uniform row structure the
// fixed-size kernels need; with a single camera that frame coordinate is held by a SubsetManifold instead).
// Whole blocks are held constant, single coordinates by HeldCoordinate.
void AddGauge(ceres::Problem* cp, BaState* st, bool eliminated_poses) {
  const std::size_t K = st->C.size(), F = st->pose.size();
  cp->SetParameterBlockConstant(st->pose[0].data());
  if (K > 0) {
    cp->SetParameterBlockConstant(st->C[0].data());
    HoldCoordinate(cp, st->dw[0].data(), 2);
  }
  for (std::size_t k = 1; k < K; ++k) HoldCoordinate(cp, st->C[k].data(), 2);
  if (eliminated_poses) {
    std::size_t cam = 0;
    int cam_c = 0;
    double cam_d = 0.0;
    for (std::size_t k = 1; k < K; ++k)
      for (int c = 0; c < 2; ++c) {
        const double d = std::abs(st->C[k][static_cast<std::size_t>(c)] - st->C[0][static_cast<std::size_t>(c)]);
        if (d > cam_d) {
          cam_d = d;
          cam = k;
          cam_c = c;
        }
      }
    if (cam > 0) {
      HoldCoordinate(cp, st->C[cam].data(), cam_c);
      return;
    }
  }
  std::size_t far = 0;
  double far_d = -1.0;
  int far_c = 1;
  for (std::size_t f = 1; f < F; ++f) {
    const double dx = st->pose[f][1] - st->pose[0][1], dy = st->pose[f][2] - st->pose[0][2];
    if (std::hypot(dx, dy) > far_d) {
      far_d = std::hypot(dx, dy);
      far = f;
      far_c = std::abs(dx) >= std::abs(dy) ? 1 : 2;
    }
  }
  if (far > 0 && far_d > 0.0) {
    if (eliminated_poses) {
      cp->SetManifold(st->pose[far].data(), new ceres::SubsetManifold(3, {far_c}));
    } else {
      HoldCoordinate(cp, st->pose[far].data(), far_c);
    }
  }
}

// Bundle adjustment of every camera (only_camera < 0) or of one camera's pose and points with the motion held
// fixed (only_camera = k: the cameras are independent given the motion).
bool Adjust(const PerspectivePlanarProblem& problem, const PerspectivePlanarOptions& options, int max_iterations,
            int only_camera, PerspectivePlanarSolution* solution, PerspectiveRefineReport* report) {
  const auto t0 = Clock::now();
  *report = PerspectiveRefineReport();
  if (!LayoutMatches(problem, *solution)) {
    report->message = "solution does not match the problem's layout";
    return false;
  }
  const auto& obs = problem.observations;
  const std::size_t K = obs.cameras.size();
  const std::size_t F = obs.utimes.size();
  BaState st = ToState(*solution);

  ceres::Problem cp;
  std::size_t N = 0;
  for (std::size_t k = 0; k < K; ++k) N += st.S[k].size();
  // Schur elimination of the points or of the frame poses, whichever leaves the smaller reduced system (as in
  // planar_refine.cc).
  const double Fd = static_cast<double>(F), Nd = static_cast<double>(N), Kd = static_cast<double>(K);
  // One camera under a fixed motion: the poses are constant, so its points are the blocks to eliminate.
  const bool one = only_camera >= 0;
  const bool eliminate_points = one || Nd * (Fd + 2) * (Fd + 2) <= Fd * (Nd + 2 * Kd) * (Nd + 2 * Kd);
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (std::size_t k = 0; k < K; ++k) {
    if (one && k != static_cast<std::size_t>(only_camera)) continue;
    const Eigen::MatrixXd& W = obs.cameras[k].W;
    for (std::size_t n = 0; n < st.S[k].size(); ++n) {
      for (std::size_t f = 0; f < F; ++f) {
        const auto fi = static_cast<Eigen::Index>(f);
        auto* cost = new PlanarReprojectionCost(W(fi, static_cast<Eigen::Index>(2 * n)),
                                                W(fi, static_cast<Eigen::Index>(2 * n + 1)), &problem.intrinsics[k],
                                                st.R0[k]);
        cp.AddResidualBlock(cost, nullptr, st.pose[f].data(), st.dw[k].data(), st.C[k].data(), st.S[k][n].data());
      }
      ordering->AddElementToGroup(st.S[k][n].data(), eliminate_points ? 0 : 1);
    }
    ordering->AddElementToGroup(st.dw[k].data(), 1);
    ordering->AddElementToGroup(st.C[k].data(), 1);
  }
  for (std::size_t f = 0; f < F; ++f) ordering->AddElementToGroup(st.pose[f].data(), eliminate_points ? 1 : 0);

  if (one) {
    for (std::size_t f = 0; f < F; ++f) cp.SetParameterBlockConstant(st.pose[f].data());
    HoldCoordinate(&cp, st.C[static_cast<std::size_t>(only_camera)].data(), 2);
  } else {
    AddGauge(&cp, &st, !eliminate_points);
  }


  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.max_num_iterations = max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.gradient_tolerance = 1e-16;
  so.num_threads = options.num_threads;
  if (options.max_time_ms > 0.0) so.max_solver_time_in_seconds = 1e-3 * options.max_time_ms;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary cs;
  ceres::Solve(so, &cp, &cs);
  report->message = cs.BriefReport();
  report->iterations = static_cast<int>(cs.iterations.size());
  report->schur_structure = cs.schur_structure_used;
  const double count = static_cast<double>((one ? st.S[static_cast<std::size_t>(only_camera)].size() : N) * F);
  report->initial_rms_px = std::sqrt(2.0 * cs.initial_cost / std::max(count, 1.0));
  report->time_ms = Ms(t0, Clock::now());
  if (!cs.IsSolutionUsable() || cs.termination_type == ceres::FAILURE) {
    report->final_rms_px = std::numeric_limits<double>::infinity();
    return false;
  }
  FromState(st, solution);
  report->final_rms_px = std::sqrt(2.0 * cs.final_cost / std::max(count, 1.0));
  report->success = std::isfinite(report->final_rms_px) &&
                    (one ? CameraMinimumDepth(*solution, static_cast<std::size_t>(only_camera)) : MinimumDepth(*solution)) > 0.0;
  if (!report->success) report->message = "a point is not in front of its camera: " + report->message;
  return report->success;
}

}  // namespace

bool RefinePerspectivePlanarMotion(const PerspectivePlanarProblem& problem, const PerspectivePlanarOptions& options,
                                   int max_iterations, PerspectivePlanarSolution* solution,
                                   PerspectiveRefineReport* report) {
  return Adjust(problem, options, max_iterations, -1, solution, report);
}

namespace {

// Affine closed form (planar_solver.h) on normalised coordinates -> perspective rig. Camera k's affine camera
// P = [rho R2 | b] (normalised image <- rig) is the scaled-orthographic approximation at its points' centroid X0:
// x ~ (R2 X + t_xy) / (r3 . X0 + t_z), so R = [R2; r1 x r2], t_xy = b / rho, t_z = 1 / rho - r3 . X0.
// `mirror` applies the reflection y -> -y to the affine solution first (alpha -> -alpha, t_y, s_y, P's y column
// negated): the affine model's global mirror image (docs/math.md §A.9), which the perspective model resolves;
// `flip` every camera's mirror through the plane (z -> -z of its points and P's z column).
PerspectivePlanarSolution AffineToPerspective(const PlanarMotionSolution& aff, bool mirror, bool flip) {
  PerspectivePlanarSolution out;
  out.utimes = aff.utimes;
  out.angle = aff.angle;
  out.t = aff.t;
  const double m = mirror ? -1.0 : 1.0;
  out.angle *= m;
  out.t.row(1) *= m;
  for (const auto& c : aff.cameras) {
    PerspectiveCameraSolution pc;
    pc.id = c.id;
    pc.point_ids = c.point_ids;
    pc.points = c.points;
    pc.points.row(1) *= m;
    Eigen::Matrix<double, 2, 3> Cm = c.P.leftCols<3>();
    Cm.col(1) *= m;
    if (flip) {  // the per-camera mirror through the plane (docs/math.md §A.9): s -> Z s, P -> P Z
      pc.points.row(2) *= -1.0;
      Cm.col(2) *= -1.0;
    }
    Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(Cm, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double rho = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
    Eigen::Matrix3d R;
    R.topRows<2>() = svd.matrixU() * svd.matrixV().leftCols<2>().transpose();
    R.row(2) = R.row(0).cross(R.row(1));
    Eigen::Vector3d X0 = Eigen::Vector3d::Zero();
    for (Eigen::Index f = 0; f < out.angle.size(); ++f) {
      Eigen::Vector3d tf(out.t(0, f), out.t(1, f), 0.0);
      X0 += (RotationAboutZ(out.angle[f]) * pc.points).rowwise().mean() + tf;
    }
    X0 /= static_cast<double>(std::max<Eigen::Index>(out.angle.size(), 1));
    const Eigen::Vector2d b = c.P.col(3);
    pc.T_camera_rig.setIdentity();
    pc.T_camera_rig.topLeftCorner<3, 3>() = R;
    pc.T_camera_rig.topRightCorner<3, 1>() = Eigen::Vector3d(b.x() / rho, b.y() / rho, 1.0 / rho - R.row(2).dot(X0));
    out.cameras.push_back(std::move(pc));
    // A near camera's points may extend beyond the affine depth 1/rho: move it back along its optical axis until
    // every point is at least 0.2 / rho in front (the bundle adjustment needs a start in front of the camera).
    const double depth = CameraMinimumDepth(out, out.cameras.size() - 1);
    if (depth < 0.2 / rho) out.cameras.back().T_camera_rig(2, 3) += 0.2 / rho - depth;
  }
  return out;
}

bool Fail(PerspectivePlanarSummary* s, PlanarMotionStatus status, const std::string& message) {
  s->status = status;
  s->message = message;
  s->has_solution = false;
  return false;
}

}  // namespace

bool UndistortTracks(const PerspectivePlanarProblem& problem, PlanarMotionProblem* normalised, std::string* why) {
  *normalised = problem.observations;
  for (std::size_t k = 0; k < normalised->cameras.size() && k < problem.intrinsics.size(); ++k) {
    const camera::Undistorter undistorter(problem.intrinsics[k]);
    Eigen::MatrixXd& W = normalised->cameras[k].W;
    for (Eigen::Index f = 0; f < W.rows(); ++f)
      for (Eigen::Index j = 0; j + 1 < W.cols(); j += 2) {
        const camera::UnprojectResult un = undistorter.Unproject(Eigen::Vector2d(W(f, j), W(f, j + 1)));
        if (!un.ok()) {
          if (why != nullptr)
            *why = "camera '" + normalised->cameras[k].id + "': a pixel lies outside the invertible part of its lens model";
          return false;
        }
        W(f, j) = un.xy.x();
        W(f, j + 1) = un.xy.y();
      }
  }
  return true;
}

bool JudgePerspectiveMotion(const PerspectivePlanarSolution& solution, const PerspectivePlanarOptions& options,
                            PlanarMotionStatus* status, std::string* message) {
  const Eigen::Index F = solution.angle.size();
  *status = PlanarMotionStatus::kOk;
  message->clear();
  double spread = 0.0;
  for (Eigen::Index f = 0; f < F; ++f) spread = std::max(spread, std::abs(solution.angle[f]));
  if (spread < options.min_rotation_rad) {
    std::ostringstream os;
    os << "the object does not rotate (largest angle from frame 0: " << spread * 180.0 / M_PI
       << " deg in the perspective estimate); rotation and the cameras' relative placement are unobservable";
    *status = PlanarMotionStatus::kNoRotation;
    *message = os.str();
    return false;
  }
  // t_f = c - R(alpha_f) s0 for a fixed rig point c of object point s0: linear LS in (c, s0).
  Eigen::MatrixXd A(2 * F, 4);
  Eigen::VectorXd b(2 * F);
  for (Eigen::Index f = 0; f < F; ++f) {
    A.block<2, 2>(2 * f, 0).setIdentity();
    A.block<2, 2>(2 * f, 2) = -PlanarRotation(solution.angle[f]);
    b.segment<2>(2 * f) = solution.t.col(f);
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  const double res = (A * x - b).norm();
  const Eigen::Vector2d tm = solution.t.rowwise().mean();
  const double spread_t = (solution.t.colwise() - tm).norm();
  if (!(res > options.min_free_translation * spread_t) || spread_t == 0.0) {
    std::ostringstream os;
    os << "the translation is a function of the angle (rotation about a fixed point: turntable or driving on a "
          "circle; residual "
       << res / std::max(spread_t, 1e-300) << " of the spread in the perspective estimate): each camera's "
       << "placement about that point is unobservable";
    *status = PlanarMotionStatus::kRotationWithoutFreeTranslation;
    *message = os.str();
    return false;
  }
  return true;
}

bool SolvePerspectivePlanarMotion(const PerspectivePlanarProblem& problem, const PerspectivePlanarOptions& options,
                                  PerspectivePlanarSolution* solution, PerspectivePlanarSummary* summary) {
  const auto t_start = Clock::now();
  *summary = PerspectivePlanarSummary();
  const auto& obs = problem.observations;
  const int K = static_cast<int>(obs.cameras.size());
  const int F = static_cast<int>(obs.utimes.size());
  summary->num_frames = F;
  summary->num_cameras = K;
  auto finish = [&](bool ok) {
    summary->total_ms = Ms(t_start, Clock::now());
    return ok;
  };
  if (K < 1) return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "no cameras"));
  if (problem.intrinsics.size() != obs.cameras.size())
    return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "one intrinsics entry per camera needed"));
  for (int k = 0; k < K; ++k) {
    const auto& c = obs.cameras[static_cast<std::size_t>(k)];
    const std::string why = problem.intrinsics[static_cast<std::size_t>(k)].Validate();
    if (!why.empty()) return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "camera '" + c.id + "': " + why));
    if (c.W.rows() != F || c.W.cols() != 2 * static_cast<Eigen::Index>(c.point_ids.size()) || !c.W.allFinite())
      return finish(Fail(summary, PlanarMotionStatus::kInvalidInput,
                         "camera '" + c.id + "': tracks must be F x 2 N_k finite pixels"));
    summary->num_points += static_cast<int>(c.point_ids.size());
  }
  if (!(problem.tag_size >= 0.0) || !std::isfinite(problem.tag_size))
    return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, "tag_size must be >= 0"));

  // 1. Normalised, undistorted coordinates.
  const auto t_init = Clock::now();
  PlanarMotionProblem normalised;
  {
    std::string why;
    if (!UndistortTracks(problem, &normalised, &why))
      return finish(Fail(summary, PlanarMotionStatus::kInvalidInput, why));
  }
  double mean_f = 0.0;
  for (int k = 0; k < K; ++k) {
    const auto& intr = problem.intrinsics[static_cast<std::size_t>(k)];
    mean_f += 0.5 * (intr.K[0] + intr.K[1]) / K;
  }

  // 2. Affine closed form as the start. Its degeneracy tests are those of the affine model; with perspective
  //    data its rank-5 residual is model error, not noise, so it is told the data are (numerically) noise-free:
  //    only exact rank deficiencies and the structural requirements (F >= 14, points) stop it here; the motion
  //    is judged on the perspective estimate (step 5).
  // Both factorisation variants (uncentred rank 5 and centred rank 4 + constant, docs/math.md §A.1), each with
  // both global reflections.
  std::vector<PerspectivePlanarSolution> starts, candidates;  // candidates: per-camera alternatives for the repair
  std::string affine_message;
  PlanarMotionStatus affine_status = PlanarMotionStatus::kNumericalFailure;
  for (PlanarFactorization fac : {PlanarFactorization::kFullSvd, PlanarFactorization::kCentredSvd}) {
    PlanarMotionOptions ao;
    ao.pixel_noise_sigma = 1e-12;
    ao.factorization = fac;
    PlanarMotionSolution affine;
    PlanarMotionSummary as;
    SolvePlanarMotion(normalised, ao, &affine, &as);
    if (!as.has_solution) {
      if (affine_message.empty()) {
        affine_message = as.message;
        affine_status = as.status;
      }
      continue;
    }
    if (summary->affine_rms_px == 0.0) summary->affine_rms_px = as.rms_px * mean_f;
    for (bool mirror : {false, true}) {
      if (mirror && !options.try_reflections) continue;
      // Per camera: its pose and points from the affine camera or from its mirror through the plane, whichever
      // fits better with the affine motion held fixed (cameras are independent given the motion).
      PerspectivePlanarSolution start = AffineToPerspective(affine, mirror, false);
      const PerspectivePlanarSolution flipped = AffineToPerspective(affine, mirror, true);
      for (int k = 0; k < K; ++k) {
        double rms[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
        PerspectivePlanarSolution trial[2] = {start, flipped};
        for (int v = 0; v < 2; ++v) {
          PerspectiveRefineReport rep;
          if (Adjust(problem, options, options.start_iterations, k, &trial[v], &rep)) rms[v] = rep.final_rms_px;
        }
        const std::size_t ks = static_cast<std::size_t>(k);
        if (rms[1] < rms[0]) start.cameras[ks] = flipped.cameras[ks];
      }
      candidates.push_back(start);
      candidates.push_back(flipped);
      starts.push_back(std::move(start));
    }
  }
  // The tag-pose start (perspective_tag_start.h, docs/math.md §D.3) when every camera sees a complete tag: it does
  // not depend on the affine form's trigonometric step, whose local minima the affine starts share.
  {
    PerspectivePlanarSolution tag_start;
    std::string why;
    if (options.try_tag_start && TagPoseStart(normalised, problem.tag_size, &tag_start, &why)) {
      summary->tag_start = static_cast<int>(starts.size());
      candidates.push_back(tag_start);
      starts.push_back(std::move(tag_start));
    }
  }
  if (starts.empty()) return finish(Fail(summary, affine_status, "affine start: " + affine_message));

  // 3. Every start refined a little; the best continued to convergence.
  summary->starts_tried = static_cast<int>(starts.size());
  summary->init_ms = Ms(t_init, Clock::now());
  const auto t_refine = Clock::now();
  double best = std::numeric_limits<double>::infinity();
  PerspectivePlanarSolution best_solution;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    PerspectiveRefineReport rep;
    const bool ok = RefinePerspectivePlanarMotion(problem, options, options.start_iterations, &starts[i], &rep);
    summary->start_rms_px.push_back(ok ? rep.final_rms_px : std::numeric_limits<double>::infinity());
    summary->iterations += rep.iterations;
    if (!ok) continue;
    ++summary->starts_converged;
    if (rep.final_rms_px < best) {
      best = rep.final_rms_px;
      best_solution = starts[i];
      summary->best_start = static_cast<int>(i);
      summary->initial_rms_px = rep.initial_rms_px;
    }
  }
  if (summary->best_start < 0)
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure,
                       "no start converged with every point in front of its cameras"));
  PerspectiveRefineReport rep;
  if (!RefinePerspectivePlanarMotion(problem, options, options.max_iterations, &best_solution, &rep))
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "bundle adjustment failed: " + rep.message));
  summary->iterations += rep.iterations;
  // Repair (docs/math.md §D.1): at the optimum every camera's RMS is about the noise level; a camera far above
  // the others sits in a local minimum of its own (a wrong per-camera depth reversal of the start). Re-seed it
  // from every affine candidate mapped into the current gauge, adjust it alone under the current motion, and
  // keep the joint adjustment if the total cost drops.
  for (int round = 0; round < K && K >= 2; ++round) {
    std::vector<double> rms(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) {
      const Eigen::MatrixXd W = ReprojectPerspectiveCamera(best_solution, problem.intrinsics[static_cast<std::size_t>(k)], k);
      const auto& Wo = obs.cameras[static_cast<std::size_t>(k)].W;
      rms[static_cast<std::size_t>(k)] = std::sqrt((W - Wo).squaredNorm() / std::max<double>(1.0, 0.5 * static_cast<double>(W.size())));
    }
    const auto worst = static_cast<std::size_t>(std::max_element(rms.begin(), rms.end()) - rms.begin());
    std::vector<double> others;
    for (std::size_t k = 0; k < rms.size(); ++k)
      if (k != worst) others.push_back(rms[k]);
    std::nth_element(others.begin(), others.begin() + static_cast<std::ptrdiff_t>(others.size() / 2), others.end());
    const double median = others[others.size() / 2];
    if (!(rms[worst] > 2.0 * median + 1e-6)) break;
    double best_camera_rms = rms[worst];
    PerspectivePlanarSolution repaired = best_solution;
    bool found = false;
    for (const auto& cand : candidates) {
      PerspectivePlanarSolution aligned;
      const PerspectiveErrors e = EvaluatePerspectiveSolution(cand, best_solution, false, &aligned);
      if (!e.valid) continue;
      PerspectivePlanarSolution trial = best_solution;
      trial.cameras[worst] = aligned.cameras[worst];
      if (!(CameraMinimumDepth(trial, worst) > 0.0)) continue;
      PerspectiveRefineReport r1;
      if (!Adjust(problem, options, options.max_iterations, static_cast<int>(worst), &trial, &r1)) continue;
      if (r1.final_rms_px < 0.9 * best_camera_rms) {
        best_camera_rms = r1.final_rms_px;
        repaired = trial;
        found = true;
      }
    }
    if (!found) break;
    PerspectiveRefineReport r2;
    if (!RefinePerspectivePlanarMotion(problem, options, options.max_iterations, &repaired, &r2) ||
        !(r2.final_rms_px < rep.final_rms_px))
      break;
    summary->iterations += r2.iterations;
    ++summary->cameras_repaired;
    rep = r2;
    best_solution = std::move(repaired);
  }
  summary->refine_ms = Ms(t_refine, Clock::now());

  // 4. Output gauge and metric scale.
  ApplyPerspectiveGauge(problem.tag_size, &best_solution, &summary->metric_scale_residual);
  summary->rms_px = PerspectiveReprojectionRms(problem, best_solution);
  if (!std::isfinite(summary->rms_px) || !(MinimumDepth(best_solution) > 0.0))
    return finish(Fail(summary, PlanarMotionStatus::kNumericalFailure, "non-finite result or a point behind a camera"));

  // 5. Degeneracy judged on the perspective estimate.
  {
    PlanarMotionStatus status = PlanarMotionStatus::kOk;
    std::string message;
    if (!JudgePerspectiveMotion(best_solution, options, &status, &message))
      return finish(Fail(summary, status, message));
  }

  if (K >= 2) summary->ambiguities.push_back({PlanarAmbiguity::kAxisTranslationPerCamera, ""});
  *solution = std::move(best_solution);
  solution->utimes = obs.utimes;
  summary->status = PlanarMotionStatus::kOk;
  summary->has_solution = true;
  if (solution->units != "m")
    summary->message = problem.tag_size > 0.0 ? "no tag corners among the points: units are arbitrary" : "";
  return finish(true);
}

}  // namespace rigrecon::planar
