// Metric mode from vanishing points over several views: constant intrinsics (joint LS) and the sign ambiguity of R
// resolved by cheirality (refplane_calibration.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_calibration.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {
namespace {

// Vanishing points K R (e_a + eps n) with a random sign and scale each (the sign carries no information).
std::vector<VanishingPoints> Vps(const Scene& s, double eps, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  std::vector<VanishingPoints> out;
  for (const SceneCamera& c : s.cameras) {
    const Eigen::Matrix3d kr = c.K * c.R_camera_world;
    Eigen::Vector3d v[3];
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d d = Eigen::Vector3d::Unit(a) + eps * Eigen::Vector3d(g(rng), g(rng), g(rng));
      v[a] = (u(rng) < 1.25 ? -1.0 : 1.0) * u(rng) * kr * d;
    }
    out.push_back({v[0], v[1], v[2]});
  }
  return out;
}

void ExpectExactUpToTheWorldGauge(const Scene& s, const VanishingCalibration& cal, bool labels_known = true) {
  ASSERT_TRUE(cal.ok()) << cal.message;
  // R_est = R_true D with one D = diag(+-1), det +1, for every view (a 180 deg rotation of the world frame);
  // with the axis labels unknown D is a proper signed permutation (the world axes relabelled).
  const Eigen::Matrix3d d = s.cameras[0].R_camera_world.transpose() * cal.R_camera_world[0];
  if (labels_known) {
    EXPECT_LE((d.cwiseAbs() - Eigen::Matrix3d::Identity()).norm(), 1e-9) << d;
  } else {
    const Eigen::Matrix3d a = d.cwiseAbs();
    EXPECT_LE((a * a.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9) << d;  // a permutation
    EXPECT_LE((a.array() * (1 - a.array())).abs().maxCoeff(), 1e-9) << d;
    EXPECT_GT(d.determinant(), 0);
  }
  for (size_t j = 0; j < s.cameras.size(); ++j) {
    EXPECT_LE((cal.K[j] - s.cameras[j].K).norm(), 1e-8 * s.cameras[j].K.norm()) << j;
    EXPECT_LE((s.cameras[j].R_camera_world * d - cal.R_camera_world[j]).norm(), 1e-9) << j;
  }
  RefPlaneOptions o;
  o.metric = true;
  const RefPlaneResult r = SolveRefPlane(cal.views, s.reference, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const AlignmentError a = AlignSimilarityToScene(s, r, /*allow_rotation=*/true);
  EXPECT_LE(a.max_rel, 1e-8);
  const Eigen::Matrix3d rot = a.T_truth_est.topLeftCorner(3, 3);
  EXPECT_GT(rot.determinant(), 0);  // no reflection
  EXPECT_LE(r.rms_px, 1e-6);
  EXPECT_EQ(FrontFraction(r, cal.views), 1.0);
  EXPECT_EQ(cal.front_fraction, 1.0);
  EXPECT_LE(cal.rms_px, 1e-6);
}

TEST(VanishingCalibration, NoiseFreeWithoutHintIsExactPerViewAndConstant) {
  for (uint64_t seed : {61, 62, 63, 64, 65}) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_views = 6;
    so.num_points = 20;
    const Scene s = RandomScene(so);
    for (IntrinsicsMode mode : {IntrinsicsMode::kPerView, IntrinsicsMode::kConstantJoint, IntrinsicsMode::kConstantAverage}) {
      VanishingCalibrationOptions o;
      o.intrinsics = mode;
      const VanishingCalibration cal = CalibrateViewsFromVanishingPoints(s.views, Vps(s, 0, seed), s.reference, o);
      SCOPED_TRACE("seed " + std::to_string(seed) + " mode " + std::to_string(static_cast<int>(mode)));
      ExpectExactUpToTheWorldGauge(s, cal);
    }
  }
}

TEST(VanishingCalibration, HintsFixTheSignChoice) {
  RandomSceneOptions so;
  so.seed = 66;
  const Scene s = RandomScene(so);
  VanishingCalibrationOptions o;
  for (const SceneCamera& c : s.cameras)
    o.R_hints.push_back(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() * c.R_camera_world);
  const VanishingCalibration cal = CalibrateViewsFromVanishingPoints(s.views, Vps(s, 0, 7), s.reference, o);
  ASSERT_TRUE(cal.ok()) << cal.message;
  for (size_t j = 0; j < s.cameras.size(); ++j)
    EXPECT_LE((cal.R_camera_world[j] - s.cameras[j].R_camera_world).norm(), 1e-9) << j;
}

// Joint LS over all views against each view's own K: with 0.01 rad of direction noise on the vanishing points
// (fixed seeds), the common focal length is closer to the truth than the per-view ones.
TEST(VanishingCalibration, ConstantIntrinsicsBeatThePerViewOnesWithNoise) {
  double per_view_sq = 0, joint_sq = 0, average_sq = 0;
  int n_views = 0, n_sets = 0, per_view_failures = 0;
  for (uint64_t seed : {71, 72, 73, 74, 75, 76, 77, 78}) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_views = 8;
    const Scene s = RandomScene(so);
    const std::vector<VanishingPoints> vps = Vps(s, 0.01, 100 + seed);
    const double f = s.cameras[0].K(0, 0);
    const auto k = JointIntrinsicsFromVanishingPoints(vps);
    ASSERT_TRUE(k.has_value());
    joint_sq += std::pow((*k)(0, 0) - f, 2);
    VanishingCalibrationOptions o;
    o.intrinsics = IntrinsicsMode::kConstantAverage;
    o.solve.min_singular_value_ratio = 0;
    const VanishingCalibration avg = CalibrateViewsFromVanishingPoints(s.views, vps, s.reference, o);
    ASSERT_TRUE(avg.ok()) << avg.message;
    average_sq += std::pow(avg.K[0](0, 0) - f, 2);
    for (double fj : avg.focal_px_per_view) {
      if (!(fj > 0)) {  // the view's own constraints gave no real focal length: counts as a failure
        ++per_view_failures;
        continue;
      }
      per_view_sq += std::pow(fj - f, 2);
      ++n_views;
    }
    ++n_sets;
    o.intrinsics = IntrinsicsMode::kConstantJoint;
    const VanishingCalibration joint = CalibrateViewsFromVanishingPoints(s.views, vps, s.reference, o);
    ASSERT_TRUE(joint.ok()) << joint.message;
    EXPECT_LE((joint.K[0] - *k).norm(), 1e-9 * k->norm());
  }
  const double per_view = std::sqrt(per_view_sq / n_views), joint = std::sqrt(joint_sq / n_sets),
               average = std::sqrt(average_sq / n_sets);
  std::printf("focal RMS error px: per view %.2f (%d of %d views without a real f), average %.2f, joint LS %.2f\n",
              per_view, per_view_failures, per_view_failures + n_views, average, joint);
  // Measured (these seeds): per view 56.9 px (1 of 64 views without a real f), average 26.3, joint LS 4.7.
  // 8 views: an unbiased average of independent estimates would be ~sqrt(8) = 2.8x better than one view; the
  // per-view f is heavy-tailed (ill-conditioned views), which the joint LS absorbs and the average does not.
  EXPECT_LE(joint, 0.25 * per_view);
  EXPECT_LE(average, 0.6 * per_view);
  EXPECT_LE(joint, average);
}

// A camera inside the point cloud (the points around it projected whether in front or behind, as a wrong
// correspondence or a wrong model would give): about half of its points are behind it for the true R, and no
// proper sign choice of its R makes its rays consistent with the other views with the points in front, so the
// calibration returns NOT_IN_FRONT instead of a reconstruction. (A camera with ALL its points behind it is not
// such a case: a sign choice then puts every point in front with inconsistent rays, seen in rms_px only.)
TEST(VanishingCalibration, PointsOnBothSidesOfACameraReturnAStatus) {
  RandomSceneOptions so;
  so.seed = 68;
  so.num_views = 5;
  so.num_points = 30;
  Scene s = RandomScene(so);
  SceneCamera& c = s.cameras[2];
  c.center_world = Eigen::Vector3d(0.2, -0.1, 1.5);
  c.R_camera_world = LookAtRotation(c.center_world, Eigen::Vector3d(5, 1, 1.2));
  int behind = 0;
  for (auto& [id, x] : s.views[2].points) {
    const Eigen::Vector3d y = c.K * c.R_camera_world * (s.points.at(id) - c.center_world);
    behind += y[2] < 0 ? 1 : 0;
    x = y.head<2>() / y[2];
  }
  ASSERT_GE(behind, 8);
  const VanishingCalibration cal = CalibrateViewsFromVanishingPoints(s.views, Vps(s, 0, 9), s.reference, {});
  EXPECT_EQ(cal.status, CalibrationStatus::kNotInFront) << cal.message << " front " << cal.front_fraction;
  EXPECT_FALSE(cal.message.empty());
  std::printf("%s\n", cal.message.c_str());
}

TEST(VanishingCalibration, BadInputIsAStatus) {
  RandomSceneOptions so;
  const Scene s = RandomScene(so);
  EXPECT_EQ(CalibrateViewsFromVanishingPoints(s.views, {}, s.reference).status, CalibrationStatus::kBadInput);
  VanishingCalibrationOptions bad;
  bad.min_front_fraction = 0;
  EXPECT_THROW(bad.Check(), InputError);
}

// The 24-fold case: each view's vanishing points in an unknown order (a random permutation per view) and with
// random signs. Without hints, the search over the 24 proper signed permutations recovers K, R up to one common
// relabelling of the world axes, and the metric reconstruction exactly.
TEST(VanishingCalibration, NoiseFreeWithUnknownAxisLabelsIsExact) {
  for (uint64_t seed : {71, 72, 73}) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_views = 5;
    so.num_points = 20;
    const Scene s = RandomScene(so);
    std::vector<VanishingPoints> vps = Vps(s, 0, seed);
    std::mt19937_64 rng(seed);
    int permuted = 0;
    for (VanishingPoints& v : vps) {
      Eigen::Vector3d a[3] = {v.x, v.y, v.z};
      std::shuffle(a, a + 3, rng);
      permuted += !(a[0] == v.x && a[1] == v.y);
      v = {a[0], a[1], a[2]};
    }
    ASSERT_GT(permuted, 0);
    VanishingCalibrationOptions o;
    o.intrinsics = IntrinsicsMode::kConstantJoint;
    o.axis_labels_known = false;
    const VanishingCalibration cal = CalibrateViewsFromVanishingPoints(s.views, vps, s.reference, o);
    SCOPED_TRACE("seed " + std::to_string(seed));
    ExpectExactUpToTheWorldGauge(s, cal, /*labels_known=*/false);
    // The same vanishing points with the labels declared known: the wrong labels cannot be fixed by signs.
    VanishingCalibrationOptions known = o;
    known.axis_labels_known = true;
    const VanishingCalibration wrong = CalibrateViewsFromVanishingPoints(s.views, vps, s.reference, known);
    EXPECT_TRUE(!wrong.ok() || wrong.rms_px > 1.0) << wrong.message << " rms " << wrong.rms_px;
  }
}

}  // namespace
}  // namespace rigrecon::refplane
