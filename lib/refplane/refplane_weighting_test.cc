// The full path on real-like data (docs/math.md §B.13): a tag rig seen by a fisheye (equidistant) and a radtan
// camera, raw distorted corners + the lens models -> undistortion with covariance propagation -> whitened linear
// solve -> refinement in raw pixels; against the refinement started from the truth, and weighted vs unweighted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Dense>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_scene.h"
#include "refplane/refplane_weighting.h"

namespace rigrecon::refplane {
namespace {

camera::CameraModel Fisheye() {
  camera::CameraModel m;
  m.image_size = {1280, 800};
  m.K = {300, 300, 640, 400};
  m.distortion = {camera::DistortionModel::kEquidistant, {-0.01, 0.005, -0.002, 0.0005}};
  return m;
}

camera::CameraModel RadTan() {
  camera::CameraModel m;
  m.image_size = {1280, 720};
  m.K = {600, 600, 640, 360};
  m.distortion = {camera::DistortionModel::kRadTan, {-0.25, 0.07, 0.0008, -0.0005}};
  return m;
}

struct TagRig {
  std::vector<View> raw;                             // distorted, noisy pixels
  std::map<std::string, camera::CameraModel> lenses;
  std::map<std::string, Eigen::Vector3d> points;     // world, reference included
  std::vector<Eigen::Matrix3d> R;                    // R_camera_world per view
  std::vector<Eigen::Vector3d> C;                    // centres (world)
  std::array<std::string, 4> reference{"ref:0", "ref:1", "ref:2", "ref:3"};
  std::map<std::string, double> max_angle_deg;       // largest off-axis angle of each point in a fisheye view
};

// Reference tag (side 0.8) on the floor z = 0, 10 tags (side 0.25) at random poses above it; 12 views around it,
// alternately fisheye (looking 55 degrees beside the rig, so corners reach ~80 degrees off-axis) and radtan.
TagRig MakeTagRig(double sigma, uint64_t seed) {
  TagRig rig;
  rig.lenses = {{"fish", Fisheye()}, {"rt", RadTan()}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma);
  const double h = 0.4;
  rig.points = {{"ref:0", {-h, -h, 0}}, {"ref:1", {h, -h, 0}}, {"ref:2", {h, h, 0}}, {"ref:3", {-h, h, 0}}};
  for (int t = 0; t < 10; ++t) {
    const Eigen::Vector3d c(1.5 * u(rng), 1.5 * u(rng), 0.9 + 0.6 * u(rng));
    const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                                  .toRotationMatrix();
    const double s = 0.125;
    const Eigen::Vector2d corner[4] = {{-s, -s}, {s, -s}, {s, s}, {-s, s}};
    for (int k = 0; k < 4; ++k)
      rig.points["tag" + std::to_string(t) + ":" + std::to_string(k)] =
          c + r.col(0) * corner[k].x() + r.col(1) * corner[k].y();
  }
  for (int j = 0; j < 12; ++j) {
    const bool fish = j % 2 == 0;
    const double a = 2 * M_PI * j / 12 + 0.1 * u(rng);
    const Eigen::Vector3d center(3.5 * std::cos(a), 3.5 * std::sin(a), 2.2 + 0.4 * u(rng));
    Eigen::Vector3d target(0.3 * u(rng), 0.3 * u(rng), 0.5);
    if (fish) target = center + Eigen::AngleAxisd(0.96, Eigen::Vector3d::UnitZ()) * (target - center);
    const Eigen::Matrix3d R = LookAtRotation(center, target);
    const camera::CameraModel& lens = rig.lenses.at(fish ? "fish" : "rt");
    View v;
    v.camera = fish ? "fish" : "rt";
    v.utime = 1000 * j;
    for (const auto& [id, X] : rig.points) {
      const Eigen::Vector3d Xc = R * (X - center);
      const double angle = std::atan2(Xc.head<2>().norm(), Xc.z()) * 180 / M_PI;
      if (Xc.z() <= 0.05 || angle > (fish ? 82.0 : 50.0)) continue;
      const Eigen::Vector2d uv = lens.Project(Xc) + Eigen::Vector2d(noise(rng), noise(rng));
      if (uv.x() < 0 || uv.y() < 0 || uv.x() > lens.image_size[0] || uv.y() > lens.image_size[1]) continue;
      v.points[id] = uv;
      if (fish) rig.max_angle_deg[id] = std::max(rig.max_angle_deg[id], angle);
    }
    rig.raw.push_back(v);
    rig.R.push_back(R);
    rig.C.push_back(center);
  }
  return rig;
}

// World -> the solver's projective frame (reference plane at infinity, reference k at the canonical basis
// e1, e2, e3, (1,1,1), docs/math.md §B.1): T = [G_{:,0} G_{:,1} 0 G_{:,2}; 0 0 1 0], G = plane -> basis (3x3).
Eigen::Matrix4d CanonicalFromWorld(const TagRig& rig) {
  std::array<Eigen::Vector2d, 4> plane;
  for (int k = 0; k < 4; ++k) plane[k] = rig.points.at(rig.reference[k]).head<2>();
  const Eigen::Matrix3d g = BasisHomography(plane).value().inverse();
  Eigen::Matrix4d t = Eigen::Matrix4d::Zero();
  t.block<3, 2>(0, 0) = g.leftCols<2>();
  t.block<3, 1>(0, 3) = g.col(2);
  t(3, 2) = 1;
  return t;
}

// The linear result's structure with the true cameras and points (undistorted pixels of each lens' K).
RefPlaneResult TruthLike(const TagRig& rig, const RefPlaneResult& like) {
  RefPlaneResult r = like;
  const Eigen::Matrix4d t = CanonicalFromWorld(rig);
  const Eigen::Matrix4d tinv = t.inverse();
  for (ViewResult& v : r.views) {
    const View& in = rig.raw[v.input_index];
    const camera::CameraModel& lens = rig.lenses.at(in.camera);
    Eigen::Matrix3d k;
    k << lens.K[0], 0, lens.K[2], 0, lens.K[1], lens.K[3], 0, 0, 1;
    Eigen::Matrix<double, 3, 4> p;
    p << rig.R[v.input_index], -rig.R[v.input_index] * rig.C[v.input_index];
    v.P = k * p * tinv;
    const Eigen::Vector4d c = t * rig.C[v.input_index].homogeneous();
    v.center = c.head<3>() / c[3];
  }
  for (auto& [id, x] : r.points) {
    const Eigen::Vector4d y = t * rig.points.at(id).homogeneous();
    x = y.head<3>() / y[3];
  }
  return r;
}

// Per-point 3-D error (relative to the RMS spread of the truth) after the projective alignment of B.9.
std::map<std::string, double> PointErrors(const TagRig& rig, const RefPlaneResult& r, double* rms) {
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> tp, ec, tc;
  std::vector<std::string> ids;
  for (const auto& [id, x] : r.points) {
    ep.push_back(x.homogeneous());
    tp.push_back(rig.points.at(id));
    ids.push_back(id);
  }
  for (const auto& [id, x] : r.plane_points) {
    ep.push_back((Eigen::Vector4d() << x, 0.0).finished());
    tp.push_back(rig.points.at(id));
    ids.push_back(id);
  }
  for (const ViewResult& v : r.views) {
    ec.push_back(v.center);
    tc.push_back(rig.C[v.input_index]);
  }
  const AlignmentError a = AlignProjective(ep, tp, ec, tc);
  EXPECT_TRUE(a.ok);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : tp) mean += x / tp.size();
  double spread = 0;
  for (const auto& x : tp) spread += (x - mean).squaredNorm() / tp.size();
  spread = std::sqrt(spread);
  std::map<std::string, double> out;
  double sum = 0;
  for (size_t i = 0; i < ep.size(); ++i) {
    const Eigen::Vector4d y = a.T_truth_est * ep[i];
    out[ids[i]] = (y.head<3>() / y[3] - tp[i]).norm() / spread;
    sum += out[ids[i]] * out[ids[i]];
  }
  *rms = std::sqrt(sum / ep.size());
  return out;
}

TEST(RefPlaneWeighting, WhiteningInvertsThePropagatedCovariance) {
  // W (A A^T) W^T = (sigma_0 / sigma_c)^2 I with A = d x / d uv, checked against central differences of Unproject.
  const camera::CameraModel fish = Fisheye();
  View v;
  v.camera = "fish";
  v.points = {{"a", {640.5, 400.2}}, {"b", {1000, 600}}, {"c", {300, 250}}};
  LensWeightingOptions o;
  o.pixel_sigma = 1.0;
  o.camera_sigma["fish"] = 0.5;
  LensWeightingSummary s;
  const std::vector<View> u = UndistortViews({v}, {{"fish", fish}}, o, &s);
  ASSERT_EQ(s.num_undistorted, 3);
  EXPECT_GT(s.max_noise_gain, 3.0);  // far off-axis corners amplify the noise
  for (const auto& [id, uv] : v.points) {
    Eigen::Matrix2d a;
    const double e = 1e-4;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[c] = e;
      const Eigen::Vector2d xp = fish.Unproject(uv + d).xy, xm = fish.Unproject(uv - d).xy;
      a.col(c) = Eigen::Vector2d(fish.K[0], fish.K[1]).asDiagonal() * (xp - xm) / (2 * e);
    }
    const Eigen::Matrix2d w = u[0].whitening.at(id);
    EXPECT_LT((w * a * a.transpose() * w.transpose() - 4.0 * Eigen::Matrix2d::Identity()).norm(), 1e-5) << id;
    EXPECT_LT((fish.ProjectNormalised(Eigen::Vector2d((u[0].points.at(id).x() - 640) / 300,
                                                      (u[0].points.at(id).y() - 400) / 300)) - uv).norm(), 1e-8);
    EXPECT_EQ(u[0].distorted_points.at(id), uv);
  }
  // A pinhole lens: undistorted = raw, W = I.
  camera::CameraModel pin = fish;
  pin.distortion = {};
  const std::vector<View> p = UndistortViews({v}, {{"fish", pin}}, LensWeightingOptions{}, nullptr);
  for (const auto& [id, uv] : v.points) {
    EXPECT_LT((p[0].points.at(id) - uv).norm(), 1e-9);
    EXPECT_LT((p[0].whitening.at(id) - Eigen::Matrix2d::Identity()).norm(), 1e-9);
  }
  LensWeightingOptions bad;
  bad.pixel_sigma = 0;
  EXPECT_THROW(bad.Check(), InputError);
}

TEST(RefPlaneWeighting, LensesComeFromTheCamerasWithADistortionModel) {
  io::Observations obs;
  const camera::CameraModel fish = Fisheye();
  obs.cameras.push_back({"fish", 1280, 800, Eigen::Vector4d(300, 300, 640, 400), fish.distortion});
  obs.cameras.push_back({"pin", 640, 480, Eigen::Vector4d(500, 500, 320, 240), {}});
  obs.cameras.push_back({"nok", 640, 480, std::nullopt, {}});
  const auto lenses = LensesFromObservations(obs);
  ASSERT_EQ(lenses.size(), 1u);
  EXPECT_EQ(lenses.at("fish").distortion, fish.distortion);
  EXPECT_EQ(lenses.at("fish").K, fish.K);
}

TEST(RefPlaneWeighting, NoiseFreeTagRigIsExactThroughTheLenses) {
  const TagRig rig = MakeTagRig(0.0, 7);
  const std::vector<View> u = UndistortViews(rig.raw, rig.lenses, LensWeightingOptions{});
  RefPlaneResult r = SolveRefPlane(u, rig.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(RawPixelRms(r, u, true), 1e-6);
  double err = 0;
  PointErrors(rig, r, &err);
  EXPECT_LT(err, 1e-7);
}

struct PathResult {
  double raw_rms = 0, raw_rms_truth = 0;          // refined from the linear result / from the truth
  double err = 0, err_truth = 0;                  // RMS 3-D corner error (relative) of the same two
  double lin_err_w = 0, lin_err_u = 0;            // linear: weighted / unweighted, all corners
  double off_w = 0, off_u = 0;                    // linear: RMS over corners seen > 65 degrees off-axis
  int off_count = 0;
  int views = 0;
};

PathResult RunPath(uint64_t seed, double sigma) {
  PathResult out;
  const TagRig rig = MakeTagRig(sigma, seed);
  for (const View& v : rig.raw)
    for (const auto& id : rig.reference) EXPECT_TRUE(v.points.count(id)) << v.camera << " " << v.utime << " " << id;
  LensWeightingOptions weighted;
  weighted.pixel_sigma = sigma;
  LensWeightingOptions unweighted = weighted;
  unweighted.whiten = false;
  const std::vector<View> uw = UndistortViews(rig.raw, rig.lenses, weighted);
  const std::vector<View> uu = UndistortViews(rig.raw, rig.lenses, unweighted);
  RefPlaneOptions so;
  so.pixel_sigma = sigma;
  so.off_plane = OffPlaneReconstruction::kTriangulate;  // near-plane tag corners finite (Eq 17 puts them at W = 0)
  RefPlaneResult lin_w = SolveRefPlane(uw, rig.reference, so);
  RefPlaneResult lin_u = SolveRefPlane(uu, rig.reference, so);
  EXPECT_TRUE(IsRefinable(lin_w)) << lin_w.message;
  EXPECT_TRUE(IsRefinable(lin_u)) << lin_u.message;
  out.views = lin_w.num_views_used;
  const auto ew = PointErrors(rig, lin_w, &out.lin_err_w);
  const auto eu = PointErrors(rig, lin_u, &out.lin_err_u);
  double sw = 0, su = 0;
  for (const auto& [id, a] : rig.max_angle_deg) {
    if (a < 65 || !ew.count(id) || !eu.count(id)) continue;
    sw += ew.at(id) * ew.at(id);
    su += eu.at(id) * eu.at(id);
    ++out.off_count;
  }
  out.off_w = std::sqrt(sw / std::max(out.off_count, 1));
  out.off_u = std::sqrt(su / std::max(out.off_count, 1));

  RefPlaneResult from_truth = TruthLike(rig, lin_w);
  RefineOptions ro;
  ro.max_iterations = 200;
  const RefineSummary s = RefineRefPlane(uw, &lin_w, ro);
  const RefineSummary st = RefineRefPlane(uw, &from_truth, ro);
  EXPECT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(st.ok) << st.message;
  std::printf("  linear %s (%s), %zu plane points, %zu excluded; refine %d it %.0f ms, from truth %d it %.0f ms\n",
              StatusName(s.status_before), lin_u.status_name(), lin_w.plane_points.size(), lin_w.excluded_points.size(),
              s.iterations, s.time_ms, st.iterations, st.time_ms);
  // The noise each camera's raw residuals imply (the "estimated" sigma_c of §B.13) is the simulated one.
  for (const auto& [cam, est] : EstimateCameraSigma(lin_w, uw)) EXPECT_NEAR(est, sigma, 0.15 * sigma) << cam;
  out.raw_rms = RawPixelRms(lin_w, uw, true);
  out.raw_rms_truth = RawPixelRms(from_truth, uw, true);
  PointErrors(rig, lin_w, &out.err);
  PointErrors(rig, from_truth, &out.err_truth);
  return out;
}

TEST(RefPlaneWeighting, RealLikeFisheyeAndRadTanRigReachesTheRefinementFromTruth) {
  const double sigma = 0.5;
  std::vector<double> ratio_off, ratio_all;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const PathResult p = RunPath(seed, sigma);
    std::printf("seed %d: %d views; refined raw rms %.4f px (from truth %.4f, ratio %.4f); corner error %.3e "
                "(from truth %.3e, ratio %.3f); linear corner error weighted %.3e unweighted %.3e; %d corners > 65 deg "
                "off-axis: weighted %.3e unweighted %.3e\n",
                static_cast<int>(seed), p.views, p.raw_rms, p.raw_rms_truth, p.raw_rms / p.raw_rms_truth, p.err,
                p.err_truth, p.err / p.err_truth, p.lin_err_w, p.lin_err_u, p.off_count, p.off_w, p.off_u);
    EXPECT_LE(p.raw_rms, 1.02 * p.raw_rms_truth) << seed;
    EXPECT_LE(p.err, 1.5 * p.err_truth) << seed;
    EXPECT_GT(p.off_count, 4) << seed;
    ratio_off.push_back(p.off_w / p.off_u);
    ratio_all.push_back(p.lin_err_w / p.lin_err_u);
  }
  std::sort(ratio_off.begin(), ratio_off.end());
  std::sort(ratio_all.begin(), ratio_all.end());
  std::printf("median weighted / unweighted linear corner error: off-axis %.3f, all %.3f\n", ratio_off[2], ratio_all[2]);
  EXPECT_LT(ratio_off[2], 0.8);
  EXPECT_LT(ratio_all[2], 0.9);
}

}  // namespace
}  // namespace rigrecon::refplane
