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

// Gauss-Newton on (angle, t) with the perspective cameras (docs/math.md §D.3): r = u(T_camera_rig (R(angle) s +
// (t, 0))) - x. False when a point leaves the front of its camera or the step fails (the caller keeps the
// affine pose).
template <typename Obs>
bool RefinePosePerspective(const std::vector<Obs>& obs, double* angle, Eigen::Vector2d* t, Eigen::VectorXd* r) {
  Eigen::MatrixXd Jm(2 * obs.size(), 3);
  for (int iter = 0; iter < 10; ++iter) {
    const double c = std::cos(*angle), sn = std::sin(*angle);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const planar::PlanarPerspectiveCamera& pc = *obs[i].cam->perspective;
      const Eigen::Matrix3d R = pc.T_camera_rig.topLeftCorner<3, 3>();
      const Eigen::Vector3d& s = obs[i].s;
      const Eigen::Vector3d X(c * s.x() - sn * s.y() + t->x(), sn * s.x() + c * s.y() + t->y(), s.z());
      const Eigen::Vector3d Xc = R * X + pc.T_camera_rig.topRightCorner<3, 1>();
      if (!(Xc.z() > 1e-9)) return false;
      Eigen::Matrix<double, 2, 3> J;
      r->segment<2>(2 * static_cast<Eigen::Index>(i)) = pc.intrinsics.Project(Xc, &J) - obs[i].x;
      const Eigen::Matrix<double, 2, 3> JR = J * R;
      Jm.block<2, 1>(2 * i, 0) = JR * Eigen::Vector3d(-sn * s.x() - c * s.y(), c * s.x() - sn * s.y(), 0);
      Jm.block<2, 2>(2 * i, 1) = JR.leftCols<2>();
    }
    if (iter == 9) break;
    const Eigen::Vector3d step = linalg::SolveLeastSquares(Jm, -*r);
    if (!step.allFinite()) return false;
    *angle += step(0);
    *t += step.tail<2>();
    if (step.norm() < 1e-13) iter = 8;  // one more evaluation at the final point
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
  // Linear: x - b - C e3 s3 = cos * C[:, 0:2] s_xy + sin * C[:, 0:2] J s_xy + C[:, 0:2] t.
  Eigen::MatrixXd A(2 * obs.size(), 4);
  Eigen::VectorXd y(2 * obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto& C = obs[i].cam->P;
    const Eigen::Vector3d& s = obs[i].s;
    const Eigen::Vector2d u = C.leftCols<2>() * s.head<2>();
    const Eigen::Vector2d v = C.leftCols<2>() * Eigen::Vector2d(-s.y(), s.x());
    A.block<2, 1>(2 * i, 0) = u;
    A.block<2, 1>(2 * i, 1) = v;
    A.block<2, 2>(2 * i, 2) = C.leftCols<2>();
    y.segment<2>(2 * i) = obs[i].x - C.col(3) - C.col(2) * s.z();
  }
  const Eigen::Vector4d z = linalg::SolveLeastSquares(A, y);
  if (!z.allFinite() || std::hypot(z(0), z(1)) < 1e-12) return std::nullopt;
  double angle = std::atan2(z(1), z(0));
  Eigen::Vector2d t = z.tail<2>();
  // Gauss-Newton on (angle, t): residual r = C (R(angle) s + (t, 0)) + b - x.
  Eigen::VectorXd r(2 * obs.size());
  Eigen::MatrixXd Jm(2 * obs.size(), 3);
  for (int iter = 0; iter < 5; ++iter) {
    const double c = std::cos(angle), sn = std::sin(angle);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& C = obs[i].cam->P;
      const Eigen::Vector3d& s = obs[i].s;
      const Eigen::Vector3d X(c * s.x() - sn * s.y() + t.x(), sn * s.x() + c * s.y() + t.y(), s.z());
      const Eigen::Vector3d dX(-sn * s.x() - c * s.y(), c * s.x() - sn * s.y(), 0);
      r.segment<2>(2 * i) = C.leftCols<3>() * X + C.col(3) - obs[i].x;
      Jm.block<2, 1>(2 * i, 0) = C.leftCols<3>() * dX;
      Jm.block<2, 2>(2 * i, 1) = C.leftCols<2>();
    }
    if (iter == 4) break;
    const Eigen::Vector3d step = linalg::SolveLeastSquares(Jm, -r);
    if (!step.allFinite()) return std::nullopt;
    angle += step(0);
    t += step.tail<2>();
    if (step.norm() < 1e-12) {
      // Recompute the residual at the final point below.
      const double c2 = std::cos(angle), s2 = std::sin(angle);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        const auto& C = obs[i].cam->P;
        const Eigen::Vector3d& s = obs[i].s;
        const Eigen::Vector3d X(c2 * s.x() - s2 * s.y() + t.x(), s2 * s.x() + c2 * s.y() + t.y(), s.z());
        r.segment<2>(2 * i) = C.leftCols<3>() * X + C.col(3) - obs[i].x;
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
