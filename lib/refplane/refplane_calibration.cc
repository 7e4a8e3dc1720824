#include "refplane/refplane_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Dense>

#include "refplane/refplane_geometry.h"

namespace rigrecon::refplane {

const char* CalibrationStatusName(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::kOk: return "OK";
    case CalibrationStatus::kBadInput: return "BAD_INPUT";
    case CalibrationStatus::kDegenerate: return "DEGENERATE";
    case CalibrationStatus::kNotInFront: return "NOT_IN_FRONT";
  }
  return "UNKNOWN";
}

void VanishingCalibrationOptions::Check() const {
  if (!(min_front_fraction > 0 && min_front_fraction <= 1))
    throw InputError("VanishingCalibrationOptions: min_front_fraction must be in (0, 1]");
  solve.Check();
}

namespace {

// The 24 proper signed permutations Q (det +1) applied on the right of R's base: R = base Q. The first 4 are
// the sign choices diag(s) {(+,+,+), (-,-,+), (-,+,-), (+,-,-)} (axis labels known); the other 20 also permute
// the axes (labels unknown).
const std::vector<Eigen::Matrix3d>& Choices() {
  static const std::vector<Eigen::Matrix3d> kChoices = [] {
    std::vector<Eigen::Matrix3d> out;
    const double signs[4][3] = {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}};
    for (const auto& s : signs) out.push_back(Eigen::Vector3d(s[0], s[1], s[2]).asDiagonal());
    int perm[3] = {0, 1, 2};
    do {
      if (perm[0] == 0 && perm[1] == 1) continue;  // the identity permutation: already in
      for (int code = 0; code < 8; ++code) {
        Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
        for (int k = 0; k < 3; ++k) q(perm[k], k) = (code >> k) & 1 ? -1.0 : 1.0;
        if (q.determinant() > 0) out.push_back(q);
      }
    } while (std::next_permutation(perm, perm + 3));
    return out;
  }();
  return kChoices;
}

int NumChoices(bool axis_labels_known) { return axis_labels_known ? 4 : static_cast<int>(Choices().size()); }

Eigen::Matrix3d WithSigns(const Eigen::Matrix3d& r, int choice) { return r * Choices()[static_cast<size_t>(choice)]; }

// Index of the choice of base closest to `r` (Frobenius norm of base Q - r).
int ChoiceOf(const Eigen::Matrix3d& base, const Eigen::Matrix3d& r, bool axis_labels_known) {
  int best = 0;
  double best_err = std::numeric_limits<double>::infinity();
  for (int c = 0; c < NumChoices(axis_labels_known); ++c) {
    const double err = (WithSigns(base, c) - r).norm();
    if (err < best_err) {
      best_err = err;
      best = c;
    }
  }
  return best;
}

double CommonScale(const std::vector<VanishingPoints>& vps) {
  double s = 0;
  int finite = 0;
  for (const VanishingPoints& vp : vps) {
    for (const Eigen::Vector3d* v : {&vp.x, &vp.y, &vp.z}) {
      if (std::abs((*v)[2]) > 1e-12 * v->norm()) {
        s += v->head<2>().norm() / std::abs((*v)[2]);
        ++finite;
      }
    }
  }
  s = finite > 0 ? s / finite : 1.0;
  return s > 0 && std::isfinite(s) ? s : 1.0;
}

// Number of point ids seen by both views.
int Common(const View& a, const View& b) {
  int c = 0;
  for (const auto& [id, x] : a.points) c += b.points.count(id) ? 1 : 0;
  return c;
}

}  // namespace

std::optional<Eigen::Matrix3d> JointIntrinsicsFromVanishingPoints(const std::vector<VanishingPoints>& vps) {
  if (vps.empty()) return std::nullopt;
  // Same constraints as CalibrateFromVanishingPoints (docs/math.md §B.7), stacked over the views in one image scaling
  // (a similarity keeps the zero-skew square-pixel form of w).
  const double s = CommonScale(vps);
  const Eigen::Matrix3d sc = Eigen::Vector3d(1 / s, 1 / s, 1).asDiagonal();
  Eigen::MatrixXd a(3 * vps.size(), 4);
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (size_t j = 0; j < vps.size(); ++j) {
    const Eigen::Vector3d v[3] = {(sc * vps[j].x).normalized(), (sc * vps[j].y).normalized(),
                                  (sc * vps[j].z).normalized()};
    for (int r = 0; r < 3; ++r) {
      const Eigen::Vector3d& p = v[pairs[r][0]];
      const Eigen::Vector3d& q = v[pairs[r][1]];
      a.row(3 * j + r) << p[0] * q[0] + p[1] * q[1], p[0] * q[2] + p[2] * q[0], p[1] * q[2] + p[2] * q[1],
          p[2] * q[2];
    }
  }
  if (!a.allFinite()) return std::nullopt;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d w = svd.matrixV().col(3);
  if (std::abs(w[0]) < 1e-14) return std::nullopt;
  const double u0 = -w[1] / w[0], v0 = -w[2] / w[0];
  const double f2 = w[3] / w[0] - u0 * u0 - v0 * v0;
  if (!(f2 > 0) || !std::isfinite(f2)) return std::nullopt;
  const double f = std::sqrt(f2);
  Eigen::Matrix3d k;
  k << s * f, 0, s * u0, 0, s * f, s * v0, 0, 0, 1;
  return k;
}

double FrontFraction(const RefPlaneResult& result, const std::vector<View>& views) {
  int front = 0, total = 0;
  for (const ViewResult& v : result.views) {
    if (v.input_index < 0 || v.input_index >= static_cast<int>(views.size())) continue;
    for (const auto& [id, x] : views[v.input_index].points) {
      auto it = result.points.find(id);
      if (it == result.points.end()) continue;
      // Metric P = K R [I | -C] with K's last row (0, 0, 1): the third coordinate is the depth (R (X - C))_3.
      const double depth = (v.P * it->second.homogeneous())[2];
      front += depth > 0 ? 1 : 0;
      ++total;
    }
  }
  return total > 0 ? static_cast<double>(front) / total : 0.0;
}

VanishingCalibration CalibrateViewsFromVanishingPoints(const std::vector<View>& views,
                                                       const std::vector<VanishingPoints>& vps,
                                                       const std::array<std::string, 4>& reference,
                                                       const VanishingCalibrationOptions& options) {
  VanishingCalibration out;
  auto finish = [&](CalibrationStatus st, const std::string& m) {
    out.status = st;
    out.message = m;
    return out;
  };
  const size_t m = views.size();
  if (vps.size() != m) return finish(CalibrationStatus::kBadInput, "one set of vanishing points per view needed");
  if (!options.R_hints.empty() && options.R_hints.size() != m)
    return finish(CalibrationStatus::kBadInput, "R_hints: empty or one per view");
  if (m < 2) return finish(CalibrationStatus::kBadInput, "need >= 2 views");

  // 1. Intrinsics.
  out.focal_px_per_view.assign(m, 0.0);
  std::vector<std::optional<Eigen::Matrix3d>> per_view(m);
  for (size_t j = 0; j < m; ++j) {
    const VanishingPointCalibration c = CalibrateFromVanishingPoints(vps[j].x, vps[j].y, vps[j].z);
    if (c.ok) {
      per_view[j] = c.K;
      out.focal_px_per_view[j] = c.focal_px;
    }
  }
  out.K.assign(m, Eigen::Matrix3d::Identity());
  if (options.intrinsics == IntrinsicsMode::kPerView) {
    for (size_t j = 0; j < m; ++j) {
      if (!per_view[j])
        return finish(CalibrationStatus::kDegenerate, "view " + std::to_string(j) + ": no real focal length");
      out.K[j] = *per_view[j];
    }
  } else if (options.intrinsics == IntrinsicsMode::kConstantJoint) {
    const auto k = JointIntrinsicsFromVanishingPoints(vps);
    if (!k) return finish(CalibrationStatus::kDegenerate, "joint intrinsics: no real focal length");
    out.K.assign(m, *k);
  } else {
    double f = 0, u0 = 0, v0 = 0;
    int n = 0;
    for (const auto& k : per_view) {
      if (!k) continue;
      f += (*k)(0, 0);
      u0 += (*k)(0, 2);
      v0 += (*k)(1, 2);
      ++n;
    }
    if (n == 0) return finish(CalibrationStatus::kDegenerate, "no view gives a real focal length");
    Eigen::Matrix3d k;
    k << f / n, 0, u0 / n, 0, f / n, v0 / n, 0, 0, 1;
    out.K.assign(m, k);
  }

  // 2. Rotations: the det +1 base of each view (signed vanishing points, third column fixes det), then the
  // sign choice by hint or by cheirality.
  std::vector<Eigen::Matrix3d> base(m);
  for (size_t j = 0; j < m; ++j) {
    base[j] = RotationFromVanishingPoints(out.K[j], vps[j].x, vps[j].y, vps[j].z);
    if (!base[j].allFinite()) return finish(CalibrationStatus::kDegenerate, "view " + std::to_string(j) + ": bad R");
  }
  out.sign_choice.assign(m, -1);
  auto hint = [&](size_t j) -> const std::optional<Eigen::Matrix3d>& {
    static const std::optional<Eigen::Matrix3d> kNone;
    return options.R_hints.empty() ? kNone : options.R_hints[j];
  };
  for (size_t j = 0; j < m; ++j)
    if (hint(j)) out.sign_choice[j] = ChoiceOf(base[j], *hint(j), options.axis_labels_known);
  if (out.sign_choice[0] < 0) out.sign_choice[0] = 0;  // the world-frame gauge (header)

  RefPlaneOptions so = options.solve;
  so.metric = true;
  auto with_calibration = [&](size_t j, int choice) {
    View v = views[j];
    v.K = out.K[j];
    v.R_camera_world = WithSigns(base[j], choice);
    return v;
  };
  // Resolve views in order of the most points shared with an already resolved view.
  std::set<size_t> todo;
  for (size_t j = 0; j < m; ++j)
    if (out.sign_choice[j] < 0) todo.insert(j);
  while (!todo.empty()) {
    size_t best_j = *todo.begin(), best_r = 0;
    int best_common = -1;
    for (size_t j : todo) {
      for (size_t r = 0; r < m; ++r) {
        if (out.sign_choice[r] < 0) continue;
        const int c = Common(views[j], views[r]);
        if (c > best_common) {
          best_common = c;
          best_j = j;
          best_r = r;
        }
      }
    }
    todo.erase(best_j);
    double best_front = -1, best_rms = std::numeric_limits<double>::infinity();
    int best_choice = -1;
    for (int c = 0; c < NumChoices(options.axis_labels_known); ++c) {
      const std::vector<View> pair = {with_calibration(best_r, out.sign_choice[best_r]), with_calibration(best_j, c)};
      const RefPlaneResult r = SolveRefPlane(pair, reference, so);
      // Two views are often near-critical (small singular value ratio); the depths are still meaningful.
      if (!r.ok() && r.status != Status::kIllConditioned) continue;
      const double front = FrontFraction(r, pair);
      // Admissible: in front (cheirality). Among the admissible, the consistent one: lowest RMS (a wrong sign
      // choice makes the rays of the view inconsistent; measured: one wrong choice of the four is often in
      // front too, so cheirality alone does not decide). Without an admissible one, the most in front (status).
      const bool adm = front >= options.min_front_fraction, best_adm = best_front >= options.min_front_fraction;
      if ((adm && (!best_adm || r.rms_px < best_rms)) || (!adm && !best_adm && front > best_front)) {
        best_front = front;
        best_rms = r.rms_px;
        best_choice = c;
      }
    }
    if (best_choice < 0) {
      return finish(CalibrationStatus::kNotInFront, "view " + std::to_string(best_j) +
                                                        ": no two-view metric solve with view " +
                                                        std::to_string(best_r) + " succeeded for any sign choice");
    }
    if (best_front < options.min_front_fraction) {
      return finish(CalibrationStatus::kNotInFront,
                    "view " + std::to_string(best_j) + ": no sign choice of R puts the points in front of the cameras "
                    "(best " + std::to_string(best_front) + " of the observations with view " +
                    std::to_string(best_r) + ")");
    }
    out.sign_choice[best_j] = best_choice;
  }

  // 3. Final check over all views.
  out.views.clear();
  out.R_camera_world.clear();
  for (size_t j = 0; j < m; ++j) {
    out.views.push_back(with_calibration(j, out.sign_choice[j]));
    out.R_camera_world.push_back(*out.views.back().R_camera_world);
  }
  const RefPlaneResult r = SolveRefPlane(out.views, reference, so);
  if (!r.ok()) return finish(CalibrationStatus::kNotInFront, std::string("metric solve: ") + r.status_name() + ": " + r.message);
  out.front_fraction = FrontFraction(r, out.views);
  out.rms_px = r.rms_px;
  if (out.front_fraction < options.min_front_fraction) {
    return finish(CalibrationStatus::kNotInFront, "only " + std::to_string(out.front_fraction) +
                                                      " of the observations in front of their camera");
  }
  return finish(CalibrationStatus::kOk, "");
}

}  // namespace rigrecon::refplane
