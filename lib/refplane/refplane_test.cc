// Geometry tests of the reference-plane solver: exact recovery up to the projective gauge (docs/math.md §B.9), minimal
// case (Thm 2), visibility patterns, dense = sparse, and every degenerate case returning its status.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "refplane/refplane_alignment.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {
namespace {

AlignmentError ScoreProjective(const Scene& scene, const RefPlaneResult& r) {
  std::vector<Eigen::Vector4d> ep;
  std::vector<Eigen::Vector3d> tp, ec, tc;
  for (const auto& [id, x] : r.points) {
    ep.push_back(x.homogeneous());
    tp.push_back(scene.points.at(id));
  }
  for (const auto& [id, x] : r.plane_points) {
    ep.push_back((Eigen::Vector4d() << x, 0.0).finished());
    tp.push_back(scene.points.at(id));
  }
  for (const ViewResult& v : r.views) {
    ec.push_back(v.center);
    tc.push_back(scene.cameras[v.input_index].center_world);
  }
  AlignmentError a = AlignProjective(ep, tp, ec, tc);
  std::vector<Eigen::Matrix<double, 3, 4>> pe, pt;
  for (const ViewResult& v : r.views) {
    pe.push_back(v.P);
    pt.push_back(scene.cameras[v.input_index].P());
  }
  a.camera_rel = CameraErrorProjective(pe, pt, a.T_truth_est);
  return a;
}

AlignmentError ScoreSimilarity(const Scene& scene, const RefPlaneResult& r, bool rotation) {
  return AlignSimilarityToScene(scene, r, rotation);
}

void ExpectExact(const Scene& scene, const RefPlaneResult& r) {
  ASSERT_TRUE(r.ok()) << r.status_name() << ": " << r.message;
  const AlignmentError a = ScoreProjective(scene, r);
  ASSERT_TRUE(a.ok);
  EXPECT_LE(a.max_rel, 1e-9);
  EXPECT_LE(a.camera_rel, 1e-9);
  EXPECT_LE(r.rms_px, 1e-6);
  EXPECT_LE(ReprojectionRms(r, scene.views), 1e-6);
  EXPECT_GT(r.singular_value_ratio, 1e6);
  EXPECT_EQ(r.null_space_dimension, 4);
}

TEST(BasisHomography, MapsCanonicalBasisToTheReferencePoints) {
  const std::array<Eigen::Vector2d, 4> x = {Eigen::Vector2d(100, 120), Eigen::Vector2d(700, 90),
                                            Eigen::Vector2d(650, 500), Eigen::Vector2d(130, 480)};
  const auto h = BasisHomography(x);
  ASSERT_TRUE(h.has_value());
  const Eigen::Vector3d basis[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                    Eigen::Vector3d::Ones()};
  for (int k = 0; k < 4; ++k) EXPECT_LE((Dehomogenize(*h * basis[k]) - x[k]).norm(), 1e-9);
  std::array<Eigen::Vector2d, 4> bad = x;
  bad[2] = 0.5 * (x[0] + x[1]);
  EXPECT_FALSE(BasisHomography(bad).has_value());
}

TEST(RefPlane, NoiseFreeFullVisibilityIsExact) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_points = 15 + static_cast<int>(seed);
    so.num_views = 4 + static_cast<int>(seed);
    const Scene scene = RandomScene(so);
    const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference);
    SCOPED_TRACE(seed);
    ExpectExact(scene, r);
    EXPECT_EQ(r.num_points_used, so.num_points);
    EXPECT_EQ(r.num_views_used, so.num_views);
    EXPECT_TRUE(r.excluded_points.empty());
  }
}

TEST(RefPlane, NoiseFreeMissingDataIsExact) {
  for (uint64_t seed = 11; seed <= 14; ++seed) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_points = 25;
    so.num_views = 8;
    so.visibility = Visibility::kMissing;
    so.missing_fraction = 0.4;
    const Scene scene = RandomScene(so);
    SCOPED_TRACE(seed);
    ExpectExact(scene, SolveRefPlane(scene.views, scene.reference));
  }
}

TEST(RefPlane, MinimalCaseTwoPointsTwoViews) {
  // Theorem 2: 2 points in 2 views determine points and centres (rank 8 = 3(2+2) - 4).
  RandomSceneOptions so;
  so.seed = 3;
  so.num_points = 2;
  so.num_views = 2;
  const Scene scene = RandomScene(so);
  const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference);
  ExpectExact(scene, r);
  EXPECT_EQ(r.visibility_rank, 8);
  EXPECT_EQ(r.visibility_dofs, 8);
}

TEST(RefPlane, BandVisibilityIsExactOnBothPaths) {
  RandomSceneOptions so;
  so.seed = 5;
  so.num_points = 129;
  so.num_views = 35;
  so.visibility = Visibility::kBand;
  so.band_width = 5;
  const Scene scene = RandomScene(so);
  RandomSceneOptions small = so;
  small.num_points = 50;
  small.num_views = 16;
  const Scene scene_small = RandomScene(small);
  {
    // The paper's 35 x 129 band (Figs 13, 17) on the automatic path (sparse at this size).
    const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference);
    EXPECT_EQ(r.path_used, SolverPath::kSparse);
    ExpectExact(scene, r);
    EXPECT_EQ(r.num_observations_used, 129 * 5);
  }
  for (SolverPath path : {SolverPath::kDense, SolverPath::kSparse}) {
    RefPlaneOptions o;
    o.path = path;
    const Scene& scene = scene_small;
    const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference, o);
    SCOPED_TRACE(SolverPathName(path));
    EXPECT_EQ(r.path_used, path);
    ExpectExact(scene, r);
  }
}

TEST(RefPlane, MetricModeWithKnownCalibrationIsExactUpToScaleAndTranslation) {
  RandomSceneOptions so;
  so.seed = 21;
  so.with_calibration = true;
  so.visibility = Visibility::kMissing;
  so.num_views = 7;
  so.num_points = 20;
  const Scene scene = RandomScene(so);
  RefPlaneOptions o;
  o.metric = true;
  const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.frame_kind, FrameKind::kMetric);
  const AlignmentError a = ScoreSimilarity(scene, r, /*rotation=*/false);
  EXPECT_LE(a.max_rel, 1e-9);
  EXPECT_GT(a.T_truth_est(0, 0), 0) << "points must be in front of the cameras (positive scale)";
  EXPECT_LE(r.rms_px, 1e-6);
  // Gauge: the reference square has unit side and its centroid at the origin.
  const Eigen::Vector3d c = 0.25 * (r.points.at("ref:0") + r.points.at("ref:1") + r.points.at("ref:2") +
                                    r.points.at("ref:3"));
  EXPECT_LE(c.norm(), 1e-9);
  EXPECT_NEAR((r.points.at("ref:0") - r.points.at("ref:1")).norm(), 1.0, 1e-9);
}

TEST(RefPlane, NoisyDenseAndSparseAgree) {
  for (uint64_t seed : {31, 32}) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_points = 60;
    so.num_views = 20;
    so.visibility = Visibility::kBand;
    so.band_width = 6;
    so.noise_px = 0.5;
    const Scene scene = RandomScene(so);
    for (Weighting w : {Weighting::kUnitRays, Weighting::kReprojection, Weighting::kWhitened}) {
      RefPlaneOptions od;
      od.path = SolverPath::kDense;
      od.weighting = w;
      RefPlaneOptions os = od;
      os.path = SolverPath::kSparse;
      const RefPlaneResult rd = SolveRefPlane(scene.views, scene.reference, od);
      const RefPlaneResult rs = SolveRefPlane(scene.views, scene.reference, os);
      ASSERT_TRUE(rd.ok()) << rd.message;
      ASSERT_TRUE(rs.ok()) << rs.message;
      // Same gauge (unit null vector, translations projected out, same sign rule): compare directly.
      double num = 0, den = 0;
      for (const auto& [id, x] : rd.points) {
        num += (x - rs.points.at(id)).squaredNorm();
        den += x.squaredNorm();
      }
      for (size_t j = 0; j < rd.views.size(); ++j) {
        num += (rd.views[j].center - rs.views[j].center).squaredNorm();
        den += rd.views[j].center.squaredNorm();
      }
      EXPECT_LE(std::sqrt(num / den), 1e-8);
      EXPECT_NEAR(rd.rms_px, rs.rms_px, 1e-8 * rd.rms_px);
      EXPECT_NEAR(rd.singular_value_ratio, rs.singular_value_ratio, 1e-6 * rd.singular_value_ratio);
      EXPECT_EQ(rd.reweight_iterations, rs.reweight_iterations);
    }
  }
}

TEST(RefPlane, NoiseFreeWhitenedWeightingIsExact) {
  RandomSceneOptions so;
  so.seed = 42;
  so.visibility = Visibility::kMissing;
  const Scene scene = RandomScene(so);
  RefPlaneOptions o;
  o.weighting = Weighting::kWhitened;
  const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference, o);
  ASSERT_TRUE(r.ok()) << r.message;
  ExpectExact(scene, r);
}

TEST(RefPlane, NoiseGivesBoundedError) {
  RandomSceneOptions so;
  so.seed = 41;
  so.num_points = 30;
  so.num_views = 8;
  so.noise_px = 0.5;
  const Scene scene = RandomScene(so);
  const RefPlaneResult r = SolveRefPlane(scene.views, scene.reference);
  ASSERT_TRUE(r.ok()) << r.message;
  // Reprojection RMS at the noise level (2-D error of sigma per coordinate: ~sqrt(2) sigma minus the dofs).
  EXPECT_LE(r.rms_px, 1.2 * std::sqrt(2.0) * so.noise_px);
  EXPECT_LE(r.rms_px, r.rms_px_unit_rays * (1 + 1e-12));
  EXPECT_LE(ScoreProjective(scene, r).points_rel, 0.02);
}

}  // namespace
}  // namespace rigrecon::refplane
