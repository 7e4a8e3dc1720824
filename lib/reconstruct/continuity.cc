#include "reconstruct/continuity.h"

#include <cmath>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Dense>

#include "linalg/linalg.h"

namespace rigrecon::reconstruct {
namespace {

// Running mean of a perspective camera's pose (weight `a` for the new one): the rotation as the nearest rotation
// to the weighted mean of the matrices (SVD), the centre as the weighted mean of the centres.
void MergePerspective(const planar::PlanarPerspectiveCamera& c, double a, planar::PlanarCameraSolution* acc) {
  if (!acc->perspective) {
    acc->perspective = c;
    return;
  }
  Eigen::Matrix4d& T = acc->perspective->T_camera_rig;
  const Eigen::Matrix3d R0 = T.topLeftCorner<3, 3>(), R1 = c.T_camera_rig.topLeftCorner<3, 3>();
  const Eigen::Vector3d C0 = -R0.transpose() * T.topRightCorner<3, 1>();
  const Eigen::Vector3d C1 = -R1.transpose() * c.T_camera_rig.topRightCorner<3, 1>();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd((1 - a) * R0 + a * R1, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = -R * ((1 - a) * C0 + a * C1);
  acc->perspective->intrinsics = c.intrinsics;
}

// The Gauss-Newton step -JtJ^-1 Jtr of 3 unknowns (angle, t1, t2) from its normal equations, accumulated per
// observation in fixed size: no per-frame allocation or QR of a 2n x 3 matrix (PoseFromCameras runs for every
// keyframe of every window and every new frame; the QR was a third of the window's warm start, bench/RESULTS.md
// session 20). nullopt when the system is singular or too ill-conditioned to trust (cond(J) beyond ~1e7).
std::optional<Eigen::Vector3d> NormalStep(const Eigen::Matrix3d& JtJ, const Eigen::Vector3d& Jtr) {
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-14)) return std::nullopt;
  const Eigen::Vector3d step = -ldlt.solve(Jtr);
  if (!step.allFinite()) return std::nullopt;
  return step;
}

// Gauss-Newton on (angle, t) with the perspective cameras (docs/math.md §D.3): r = u(T_camera_rig (R(angle) s +
// (t, 0))) - x. False when a point leaves the front of its camera or the step fails (the caller keeps the
// affine pose).
template <typename Obs>
bool RefinePosePerspective(const std::vector<Obs>& obs, double* angle, Eigen::Vector2d* t, Eigen::VectorXd* r) {
  for (int iter = 0; iter < 10; ++iter) {
    const double c = std::cos(*angle), sn = std::sin(*angle);
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const planar::PlanarPerspectiveCamera& pc = *obs[i].cam->perspective;
      const Eigen::Matrix3d R = pc.T_camera_rig.topLeftCorner<3, 3>();
      const Eigen::Vector3d& s = obs[i].s;
      const Eigen::Vector3d X(c * s.x() - sn * s.y() + t->x(), sn * s.x() + c * s.y() + t->y(), s.z());
      const Eigen::Vector3d Xc = R * X + pc.T_camera_rig.topRightCorner<3, 1>();
      if (!(Xc.z() > 1e-9)) return false;
      Eigen::Matrix<double, 2, 3> J;
      const Eigen::Vector2d ri = pc.intrinsics.Project(Xc, &J) - obs[i].x;
      r->segment<2>(2 * static_cast<Eigen::Index>(i)) = ri;
      const Eigen::Matrix<double, 2, 3> JR = J * R;
      Eigen::Matrix<double, 2, 3> Ji;
      Ji.col(0) = JR * Eigen::Vector3d(-sn * s.x() - c * s.y(), c * s.x() - sn * s.y(), 0);
      Ji.rightCols<2>() = JR.leftCols<2>();
      JtJ.noalias() += Ji.transpose() * Ji;
      Jtr.noalias() += Ji.transpose() * ri;
    }
    if (iter == 9) break;
    const std::optional<Eigen::Vector3d> step = NormalStep(JtJ, Jtr);
    if (!step) return false;
    *angle += (*step)(0);
    *t += step->tail<2>();
    if (step->norm() < 1e-13) iter = 8;  // one more evaluation at the final point
  }
  return r->allFinite();
}

}  // namespace

void MergeIntoRig(const planar::PlanarMotionSolution& aligned, RigModel* rig, int max_weight) {
  for (const planar::PlanarCameraSolution& c : aligned.cameras) {
    auto it = rig->cameras.find(c.id);
    if (it == rig->cameras.end()) {
      rig->cameras[c.id] = c;
      rig->camera_weight[c.id] = 1;
      for (const auto& id : c.point_ids) rig->point_weight[c.id][id] = 1;
      continue;
    }
    planar::PlanarCameraSolution& acc = it->second;
    int& n = rig->camera_weight[c.id];
    const double a = 1.0 / (n + 1);
    acc.P = (1 - a) * acc.P + a * c.P;
    acc.rho = (1 - a) * acc.rho + a * c.rho;
    if (c.perspective) MergePerspective(*c.perspective, a, &acc);
    n = std::min(n + 1, max_weight);
    auto& weights = rig->point_weight[c.id];
    for (std::size_t n = 0; n < c.point_ids.size(); ++n) {
      const std::string& id = c.point_ids[n];
      const Eigen::Vector3d s = c.points.col(static_cast<Eigen::Index>(n));
      int& m = weights[id];
      const std::optional<Eigen::Vector3d> p = acc.FindPoint(id);
      if (!p || m == 0) {
        acc.SetPoint(id, s);
        m = 1;
      } else {
        const double b = 1.0 / (m + 1);
        acc.SetPoint(id, (1 - b) * *p + b * s);
        m = std::min(m + 1, max_weight);
      }
    }
  }
  ++rig->windows_merged;
}

std::optional<FramePose> PoseFromCameras(const RigModel& rig, const std::vector<std::string>& camera_ids,
                                         const std::vector<sync::PointMap>& observations, int64_t utime) {
  struct Obs {
    const planar::PlanarCameraSolution* cam;
    Eigen::Vector3d s;
    Eigen::Vector2d x;
  };
  std::vector<Obs> obs;
  for (std::size_t k = 0; k < camera_ids.size() && k < observations.size(); ++k) {
    auto it = rig.cameras.find(camera_ids[k]);
    if (it == rig.cameras.end()) continue;
    for (const auto& [id, x] : observations[k]) {
      if (const std::optional<Eigen::Vector3d> p = it->second.FindPoint(id)) obs.push_back({&it->second, *p, x});
    }
  }
  if (obs.size() < 3) return std::nullopt;
  // Linear: x - b - C e3 s3 = cos * C[:, 0:2] s_xy + sin * C[:, 0:2] J s_xy + C[:, 0:2] t, 2 rows per point
  // (A z = y, z = (cos, sin, t1, t2)), by its normal equations (4 x 4, accumulated per point); by QR of A when
  // those are too ill-conditioned to trust.
  auto linear_row = [&](std::size_t i, Eigen::Matrix<double, 2, 4>* a, Eigen::Vector2d* yi) {
    const auto& C = obs[i].cam->P;
    const Eigen::Vector3d& s = obs[i].s;
    a->col(0) = C.leftCols<2>() * s.head<2>();
    a->col(1) = C.leftCols<2>() * Eigen::Vector2d(-s.y(), s.x());
    a->rightCols<2>() = C.leftCols<2>();
    *yi = obs[i].x - C.col(3) - C.col(2) * s.z();
  };
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Aty = Eigen::Vector4d::Zero();
  for (std::size_t i = 0; i < obs.size(); ++i) {
    Eigen::Matrix<double, 2, 4> a;
    Eigen::Vector2d yi;
    linear_row(i, &a, &yi);
    AtA.noalias() += a.transpose() * a;
    Aty.noalias() += a.transpose() * yi;
  }
  Eigen::Vector4d z;
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(AtA);
  if (ldlt.info() == Eigen::Success && ldlt.rcond() > 1e-14) {
    z = ldlt.solve(Aty);
  } else {
    Eigen::MatrixXd A(2 * obs.size(), 4);
    Eigen::VectorXd y(2 * obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      Eigen::Matrix<double, 2, 4> a;
      Eigen::Vector2d yi;
      linear_row(i, &a, &yi);
      A.block<2, 4>(2 * static_cast<Eigen::Index>(i), 0) = a;
      y.segment<2>(2 * static_cast<Eigen::Index>(i)) = yi;
    }
    z = linalg::SolveLeastSquares(A, y);
  }
  if (!z.allFinite() || std::hypot(z(0), z(1)) < 1e-12) return std::nullopt;
  double angle = std::atan2(z(1), z(0));
  Eigen::Vector2d t = z.tail<2>();
  // Gauss-Newton on (angle, t): residual r = C (R(angle) s + (t, 0)) + b - x.
  Eigen::VectorXd r(2 * obs.size());
  for (int iter = 0; iter < 5; ++iter) {
    const double c = std::cos(angle), sn = std::sin(angle);
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& C = obs[i].cam->P;
      const Eigen::Vector3d& s = obs[i].s;
      const Eigen::Vector3d X(c * s.x() - sn * s.y() + t.x(), sn * s.x() + c * s.y() + t.y(), s.z());
      const Eigen::Vector3d dX(-sn * s.x() - c * s.y(), c * s.x() - sn * s.y(), 0);
      const Eigen::Vector2d ri = C.leftCols<3>() * X + C.col(3) - obs[i].x;
      r.segment<2>(2 * static_cast<Eigen::Index>(i)) = ri;
      Eigen::Matrix<double, 2, 3> Ji;
      Ji.col(0) = C.leftCols<3>() * dX;
      Ji.rightCols<2>() = C.leftCols<2>();
      JtJ.noalias() += Ji.transpose() * Ji;
      Jtr.noalias() += Ji.transpose() * ri;
    }
    if (iter == 4) break;
    const std::optional<Eigen::Vector3d> step = NormalStep(JtJ, Jtr);
    if (!step) return std::nullopt;
    angle += (*step)(0);
    t += step->tail<2>();
    if (step->norm() < 1e-12) {
      // Recompute the residual at the final point below.
      const double c2 = std::cos(angle), s2 = std::sin(angle);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        const auto& C = obs[i].cam->P;
        const Eigen::Vector3d& s = obs[i].s;
        const Eigen::Vector3d X(c2 * s.x() - s2 * s.y() + t.x(), s2 * s.x() + c2 * s.y() + t.y(), s.z());
        r.segment<2>(2 * static_cast<Eigen::Index>(i)) = C.leftCols<3>() * X + C.col(3) - obs[i].x;
      }
      break;
    }
  }
  // Perspective cameras (every observation's camera has a pose and intrinsics): refined in the perspective model.
  bool perspective = true;
  for (const Obs& o : obs) perspective = perspective && o.cam->perspective.has_value();
  if (perspective) {
    double pa = angle;
    Eigen::Vector2d pt = t;
    Eigen::VectorXd pr(2 * obs.size());
    if (RefinePosePerspective(obs, &pa, &pt, &pr)) {
      angle = pa;
      t = pt;
      r = pr;
    }
  }
  FramePose pose;
  pose.utime = utime;
  pose.angle = std::atan2(std::sin(angle), std::cos(angle));
  pose.t = t;
  pose.num_points = static_cast<int>(obs.size());
  pose.rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(obs.size()));
  return pose;
}

}  // namespace rigrecon::reconstruct
