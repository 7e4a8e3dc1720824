// Result JSON round trip, reference-id parsing, the batch binaries end to end (rigrecon-solve / rigrecon-eval
// refplane on files written from a synthetic scene), bundle adjustment and the Sturm-Triggs baseline, and the
// metric helpers (vanishing points, reference square).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "io/groundtruth.h"
#include "io/json_util.h"
#include "io/observations.h"
#include "refplane/refplane_alignment.h"
#include "refplane/refplane_geometry.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_cli.h"
#include "refplane/refplane_result_io.h"
#include "refplane/refplane_scene.h"

namespace rigrecon::refplane {
namespace {

namespace fs = std::filesystem;

std::string Rename(const std::string& id) { return id.rfind("ref:", 0) == 0 ? "20:" + id.substr(4) : id; }

// Observations + ground truth files of a scene, reference ids renamed to tag 20's corners.
void WriteScene(const Scene& s, const std::string& obs_path, const std::string& truth_path) {
  io::Observations obs;
  io::GroundTruth gt;
  for (size_t j = 0; j < s.views.size(); ++j) {
    const SceneCamera& c = s.cameras[j];
    io::CameraInfo ci;
    ci.id = s.views[j].camera;
    ci.width = 1280;
    ci.height = 720;
    ci.K = Eigen::Vector4d(c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2));
    obs.cameras.push_back(ci);
    io::ObservationFrame f;
    f.camera = ci.id;
    f.utime = s.views[j].utime;
    for (const auto& [id, x] : s.views[j].points) f.points[Rename(id)] = x;
    obs.frames.push_back(f);
    io::TruthCamera tc;
    tc.id = ci.id;
    tc.width = 1280;
    tc.height = 720;
    tc.K = ci.K;
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.topLeftCorner<3, 3>() = c.R_camera_world;
    t.topRightCorner<3, 1>() = -c.R_camera_world * c.center_world;
    tc.T_camera_world = t;
    gt.cameras.push_back(tc);
  }
  for (const auto& [id, x] : s.points) gt.world_points[Rename(id)] = x;
  gt.world_tag_ids = {20};
  gt.reference_tag = 20;
  io::WriteObservations(obs, obs_path);
  io::WriteGroundTruth(gt, truth_path);
}

TEST(RefPlaneIo, ReferenceIds) {
  EXPECT_EQ(ParseReferenceIds("20"), (std::array<std::string, 4>{"20:0", "20:1", "20:2", "20:3"}));
  EXPECT_EQ(ParseReferenceIds("a:1, b:2,c:3,d:4"), (std::array<std::string, 4>{"a:1", "b:2", "c:3", "d:4"}));
  EXPECT_THROW(ParseReferenceIds("a:1,b:2"), InputError);
  EXPECT_THROW(ParseReferenceIds("a:1,,b:2,c"), InputError);
}

TEST(RefPlaneIo, ResultJsonRoundTrip) {
  RandomSceneOptions so;
  so.seed = 51;
  const Scene s = RandomScene(so);
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
  ASSERT_TRUE(r.ok());
  const RefPlaneResult back = ParseRefPlaneResult(RefPlaneResultToJson(r));
  EXPECT_EQ(back.status, r.status);
  EXPECT_EQ(back.reference, r.reference);
  ASSERT_EQ(back.points.size(), r.points.size());
  for (const auto& [id, x] : r.points) EXPECT_LE((back.points.at(id) - x).norm(), 1e-12 * (1 + x.norm()));
  EXPECT_EQ(back.plane_points.size(), 4u);
  ASSERT_EQ(back.views.size(), r.views.size());
  EXPECT_LE((back.views[2].P - r.views[2].P).norm(), 1e-12 * r.views[2].P.norm());
  EXPECT_NEAR(ReprojectionRms(back, s.views), r.rms_px, 1e-9);
  EXPECT_THROW(ParseRefPlaneResult("{\"format\": \"rigrecon.planar_result/1\"}"), InputError);
}

class Binaries : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = std::string(RIGRECON_BINARY_DIR) + "/bin/";
    ASSERT_TRUE(fs::exists(bin_ + "rigrecon-solve")) << "build rigrecon-solve first";
    ASSERT_TRUE(fs::exists(bin_ + "rigrecon-eval")) << "build rigrecon-eval first";
    dir_ = fs::temp_directory_path() / ("refplane_tools_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int Run(const std::string& cmd) {
    const int rc = std::system((cmd + " > " + (dir_ / "log.txt").string() + " 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  std::string Log() { return io::ReadTextFile((dir_ / "log.txt").string()); }
  // A noise-free random scene with full visibility written to obs_ / truth_.
  Scene WriteRandomScene(uint64_t seed, int num_points, int num_views) {
    RandomSceneOptions so;
    so.seed = seed;
    so.num_points = num_points;
    so.num_views = num_views;
    Scene s = RandomScene(so);
    obs_ = (dir_ / "obs.json").string();
    truth_ = (dir_ / "truth.json").string();
    WriteScene(s, obs_, truth_);
    return s;
  }
  std::string obs_, truth_;
  std::string bin_;
  fs::path dir_;
};

TEST_F(Binaries, SolveAndEvalProjectiveAndMetric) {
  RandomSceneOptions so;
  so.seed = 52;
  so.num_points = 25;
  so.num_views = 7;
  so.visibility = Visibility::kMissing;
  so.noise_px = 0.2;
  const Scene s = RandomScene(so);
  const std::string obs = (dir_ / "obs.json").string(), truth = (dir_ / "truth.json").string();
  const std::string out = (dir_ / "result.json").string(), ev = (dir_ / "eval.json").string();
  WriteScene(s, obs, truth);
  ASSERT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --out " + out + " --refine"), 0) << Log();
  const RefPlaneResult r = ReadRefPlaneResult(out);
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_TRUE(r.refined);
  EXPECT_LE(r.rms_px, r.rms_px_before_refine);
  EXPECT_LE(r.rms_px, 0.3);
  ASSERT_EQ(Run(bin_ + "rigrecon-eval refplane --result " + out + " --truth " + truth + " --json " + ev +
                " --max-rel 0.05"), 0) << Log();
  const io::Json j = io::ParseJson(io::ReadTextFile(ev), "eval");
  EXPECT_EQ(j["alignment"], "projective");
  EXPECT_LE(j["max_rel"].get<double>(), 0.05);
  // A bound that cannot hold makes the eval exit 1; a bad reference id exits 2.
  EXPECT_EQ(Run(bin_ + "rigrecon-eval refplane --result " + out + " --truth " + truth + " --max-rel 1e-12"), 1);
  EXPECT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 1,2 --out " + out), 2) << Log();
  // Metric mode: K from the file, R from the reference square; scored with a similarity.
  ASSERT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20:0,20:1,20:2,20:3 --metric " +
                "--reference-size 6 --out " + out), 0) << Log();
  const RefPlaneResult rm = ReadRefPlaneResult(out);
  EXPECT_EQ(rm.frame_kind, FrameKind::kMetric);
  EXPECT_NEAR((rm.points.at("20:0") - rm.points.at("20:1")).norm(), 6.0, 0.1);
  ASSERT_EQ(Run(bin_ + "rigrecon-eval refplane --result " + out + " --truth " + truth + " --json " + ev +
                " --max-rel 0.05"), 0) << Log();
  EXPECT_EQ(io::ParseJson(io::ReadTextFile(ev), "eval")["alignment"], "similarity");
}

TEST_F(Binaries, MetricFromReferenceGeometryAndFromVanishingPoints) {
  const int num_points = 20;
  const Scene s = WriteRandomScene(55, num_points, 6);
  const std::string &obs = obs_, &truth = truth_;
  const std::string out = (dir_ / "result.json").string(), ev = (dir_ / "eval.json").string();
  // The reference square +-3 declared as the measured quadrilateral it is: exact, in the world frame.
  ASSERT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --metric " +
                "--reference-geometry=-3,-3,3,-3,3,3,-3,3 --out " + out), 0) << Log();
  const RefPlaneResult r = ReadRefPlaneResult(out);
  EXPECT_EQ(r.frame_kind, FrameKind::kMetric);
  int compared = 0;
  for (const auto& [id, x] : s.points) {
    if (id.rfind("p:", 0) != 0) continue;
    ASSERT_TRUE(r.points.count(id)) << id;
    EXPECT_LT((r.points.at(id) - x).norm(), 1e-6) << id;
    ++compared;
  }
  EXPECT_EQ(compared, num_points);
  // Declared as a 6 x 3 rectangle: the images contradict it, exit 2 naming the reference.
  EXPECT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --metric " +
                "--reference-geometry=-3,-1.5,3,-1.5,3,1.5,-3,1.5 --out " + out), 2) << Log();
  EXPECT_NE(Log().find("reference 20:0,20:1,20:2,20:3"), std::string::npos) << Log();
  // Vanishing points: the images of the world axes K R e_a per view, x as a point, y and z as line segments.
  io::Json vp;
  vp["format"] = "rigrecon.vanishing_points/1";
  vp["views"] = io::Json::array();
  for (size_t j = 0; j < s.views.size(); ++j) {
    const Eigen::Matrix<double, 3, 4> P = s.cameras[j].P();
    io::Json v;
    v["camera"] = s.views[j].camera;
    v["utime"] = s.views[j].utime;
    v["x"] = io::VectorToJson(Eigen::Vector3d(P.col(0)));
    for (const char* axis : {"y", "z"}) {
      const Eigen::Vector3d dir = std::string(axis) == "y" ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
      io::Json segs = io::Json::array();
      for (const Eigen::Vector3d& base : {Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(1, -1, 1), Eigen::Vector3d(-1, 1, 1.5)}) {
        const Eigen::Vector3d a = P * base.homogeneous(), b = P * (base + dir).homogeneous();
        segs.push_back({io::VectorToJson(Eigen::Vector2d(a.head<2>() / a[2])), io::VectorToJson(Eigen::Vector2d(b.head<2>() / b[2]))});
      }
      v["lines"][axis] = segs;
    }
    vp["views"].push_back(v);
  }
  const std::string vpf = (dir_ / "vp.json").string();
  io::WriteTextFile(vpf, vp.dump(1));
  ASSERT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --vanishing-points " + vpf +
                " --out " + out), 0) << Log();
  EXPECT_EQ(ReadRefPlaneResult(out).frame_kind, FrameKind::kMetric);
  ASSERT_EQ(Run(bin_ + "rigrecon-eval refplane --result " + out + " --truth " + truth + " --json " + ev +
                " --max-rel 1e-6"), 0) << Log();
  // A view missing from the file is an input error naming it.
  vp["views"].erase(vp["views"].begin());
  io::WriteTextFile(vpf, vp.dump(1));
  EXPECT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --vanishing-points " + vpf +
                " --out " + out), 2) << Log();
  EXPECT_NE(Log().find("no vanishing points for view"), std::string::npos) << Log();
}

TEST_F(Binaries, BadVanishingPointsFileExitsTwoWithOneLineNamingIt) {
  const Scene s = WriteRandomScene(56, 12, 3);
  const std::string& obs = obs_;
  const std::string out = (dir_ / "result.json").string(), vpf = (dir_ / "vp.json").string();
  auto view = [&](size_t j) {
    return "{\"camera\": \"" + s.views[j].camera + "\", \"utime\": " + std::to_string(s.views[j].utime);
  };
  const std::string seg = "[[0, 0], [10, 1]]";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"{not json", "vp.json"},
      {"{\"format\": \"rigrecon.observations/1\", \"views\": []}", "format"},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) + ", \"x\": [1, 0, 0], \"y\": [0, 1, 0]}]}",
       "no vanishing point \"z\""},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) +
           ", \"x\": [1, 0, 0], \"y\": [0, 1, 0], \"lines\": {\"z\": [" + seg + "]}}]}",
       "need >= 2 line segments"},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) +
           ", \"x\": [1, 0, 0], \"y\": [0, 1, 0], \"lines\": {\"z\": [" + seg + ", [[5, 5], [5, 5]]]}}]}",
       "equal end points"},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) + ", \"x\": [0, 0, 0], \"y\": [0, 1, 0], \"z\": [0, 0, 1]}]}",
       "not finite"},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) + ", \"x\": [1, 0], \"y\": [0, 1, 0], \"z\": [0, 0, 1]}]}",
       "vp.json"},
      {"{\"format\": \"rigrecon.vanishing_points/1\", \"views\": [" + view(0) + ", \"x\": [1, 0, 0], \"y\": [0, 1, 0], \"z\": [0, 0, 1]}]}",
       "no vanishing points for view (camera " + s.views[1].camera},
  };
  for (const auto& [text, expect] : bad) {
    io::WriteTextFile(vpf, text);
    EXPECT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --vanishing-points " + vpf +
                  " --out " + out), 2) << text << "\n" << Log();
    const std::string log = Log();
    EXPECT_NE(log.find(expect), std::string::npos) << text << "\n" << log;
    EXPECT_NE(log.find("vp.json"), std::string::npos) << "the line names the file: " << log;
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  }
}

TEST_F(Binaries, UnsolvableInputExitsOne) {
  RandomSceneOptions so;
  so.seed = 53;
  so.num_points = 1;
  so.num_views = 3;
  const Scene s = RandomScene(so);
  const std::string obs = (dir_ / "obs.json").string(), truth = (dir_ / "truth.json").string();
  WriteScene(s, obs, truth);
  EXPECT_EQ(Run(bin_ + "rigrecon-solve refplane --in " + obs + " --reference 20 --out " + (dir_ / "r.json").string()), 1);
  EXPECT_NE(Log().find("TOO_FEW_POINTS"), std::string::npos) << Log();
}

TEST(RefPlaneRefine, BundleAdjustmentLowersTheRmsProjectiveAndMetric) {
  RandomSceneOptions so;
  so.seed = 54;
  so.num_points = 30;
  so.num_views = 6;
  so.noise_px = 1.0;
  so.with_calibration = true;
  const Scene s = RandomScene(so);
  for (bool metric : {false, true}) {
    RefPlaneOptions o;
    o.metric = metric;
    o.weighting = Weighting::kUnitRays;
    RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
    ASSERT_TRUE(r.ok()) << r.message;
    const double before = r.rms_px;
    const RefineSummary sum = RefineRefPlane(s.views, &r);
    ASSERT_TRUE(sum.ok) << sum.message;
    EXPECT_NEAR(sum.rms_before_px, before, 1e-9);
    EXPECT_LT(sum.rms_after_px, before);
    EXPECT_NEAR(r.rms_px, sum.rms_after_px, 1e-9);
    EXPECT_NEAR(ReprojectionRms(r, s.views), r.rms_px, 1e-9);
    // At the optimum the residual is below the noise (sqrt(2) sigma for 2-D errors, minus the fitted dofs).
    EXPECT_LT(r.rms_px, std::sqrt(2.0) * so.noise_px);
  }
}

// With a perfect basis the re-weighted linear solution is the ML estimate of its own model P_j = H_j [I | -Q_j]:
// bundle adjustment that keeps the basis (refines only centres and points) cannot lower its RMS by more than
// the fixed-point iteration's residual change, and both sit near the expected ML residual of that model
// (3m + 3n - 4 parameters): the claim of bench/RESULTS.md (## refplane), here on fixed seeds.
TEST(RefPlaneRefine, LinearSolutionIsAtTheExactBasisOptimum) {
  for (PaperSequence seq : {PaperSequence::kCircle, PaperSequence::kTranslation}) {
    double sum_rms = 0;
    const int trials = 4;
    for (int t = 0; t < trials; ++t) {
      PaperSceneOptions po;
      po.sequence = seq;
      po.noise_px = 1.0;
      po.perfect_basis = true;
      po.seed = 700 + t;
      const Scene s = PaperCubeScene(po);
      RefPlaneOptions o;
      o.min_singular_value_ratio = 0;
      RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
      ASSERT_TRUE(r.ok()) << r.message;
      RefineOptions ro;
      ro.keep_basis = true;
      const RefPlaneResult linear = r;
      const RefineSummary sum = RefineRefPlane(s.views, &r, ro);
      EXPECT_LE(sum.rms_after_px, sum.rms_before_px * (1 + 1e-9));
      EXPECT_GE(sum.rms_after_px, sum.rms_before_px * (1 - 5e-3)) << "linear solution not at the optimum";
      for (size_t j = 0; j < r.views.size(); ++j) {
        EXPECT_LE((r.views[j].P.leftCols<3>() - linear.views[j].H).norm(), 1e-12 * linear.views[j].H.norm());
      }
      // The unconstrained BA (free P_j, reference points fixed) fits lower: it moves the exact reference rows.
      RefPlaneResult free_ba = linear;
      const RefineSummary fs = RefineRefPlane(s.views, &free_ba);
      EXPECT_LT(fs.rms_after_px, sum.rms_after_px);
      sum_rms += sum.rms_after_px;
    }
    const double expected = MlExpectedRmsExactBasis(1.0, 8, 26);
    EXPECT_NEAR(sum_rms / trials, expected, 0.05 * expected);
  }
}

TEST(RefPlaneSturmTriggs, NoiseFreeConvergesToZeroResidual) {
  for (PaperSequence seq : {PaperSequence::kCircle, PaperSequence::kTranslation}) {
    PaperSceneOptions po;
    po.sequence = seq;
    const Scene s = PaperCubeScene(po);
    const SturmTriggsResult st = SturmTriggs(s.views);
    ASSERT_TRUE(st.ok) << st.message;
    EXPECT_LE(st.rms_px, 1e-6) << st.iterations;
    EXPECT_EQ(st.X.size(), 30u);
    const RefPlaneResult r = SolveRefPlane(s.views, s.reference);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LE(r.rms_px, 1e-6);
  }
}

TEST(RefPlaneMetric, VanishingPointsGiveKAndRWithTheirSigns) {
  RandomSceneOptions so;
  so.seed = 55;
  so.num_views = 4;
  const Scene s = RandomScene(so);
  for (const SceneCamera& c : s.cameras) {
    Eigen::Matrix3d k = c.K;
    k(0, 2) = 610;  // principal point off the image centre
    const Eigen::Matrix3d kr = k * c.R_camera_world;
    const Eigen::Vector3d vx = kr.col(0), vy = kr.col(1), vz = kr.col(2);  // signed vanishing points
    const VanishingPointCalibration cal = CalibrateFromVanishingPoints(vx, vy, vz);
    ASSERT_TRUE(cal.ok);
    EXPECT_LE((cal.K - k).norm(), 1e-6 * k.norm());
    EXPECT_LE((cal.R_camera_world - c.R_camera_world).norm(), 1e-9);
    // Unsigned vanishing points (two flipped): the hint resolves the 4-fold ambiguity.
    Eigen::Matrix3d hint = c.R_camera_world;
    hint += 0.1 * Eigen::Matrix3d::Ones();
    const VanishingPointCalibration cal2 = CalibrateFromVanishingPoints(-vx, -vy, vz, &hint);
    ASSERT_TRUE(cal2.ok);
    EXPECT_LE((cal2.R_camera_world - c.R_camera_world).norm(), 1e-9);
    const VanishingPointCalibration wrong = CalibrateFromVanishingPoints(-vx, -vy, vz);
    EXPECT_GT((wrong.R_camera_world - c.R_camera_world).norm(), 1.0);
  }
}

TEST(RefPlaneMetric, VanishingPointCalibrationFeedsAnExactMetricReconstruction) {
  RandomSceneOptions so;
  so.seed = 56;
  so.num_views = 6;
  so.num_points = 20;
  Scene s = RandomScene(so);
  for (size_t j = 0; j < s.views.size(); ++j) {
    const Eigen::Matrix3d kr = s.cameras[j].K * s.cameras[j].R_camera_world;
    // Vanishing points known up to sign; "points in front" of a rough hint (the true R rotated by 10 deg).
    const Eigen::Matrix3d hint =
        Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitY()).toRotationMatrix() * s.cameras[j].R_camera_world;
    const VanishingPointCalibration cal = CalibrateFromVanishingPoints(kr.col(0), -kr.col(1), -kr.col(2), &hint);
    ASSERT_TRUE(cal.ok);
    s.views[j].K = cal.K;
    s.views[j].R_camera_world = cal.R_camera_world;
  }
  RefPlaneOptions o;
  o.metric = true;
  const RefPlaneResult r = SolveRefPlane(s.views, s.reference, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const AlignmentError a = AlignSimilarityToScene(s, r, /*allow_rotation=*/false);
  EXPECT_LE(a.max_rel, 1e-8);
  EXPECT_GT(a.T_truth_est(0, 0), 0);  // in front: positive scale, no reflection
  EXPECT_LE(r.rms_px, 1e-6);
}

TEST(RefPlaneMetric, RotationFromTheReferenceSquare) {
  RandomSceneOptions so;
  so.seed = 57;
  const Scene s = RandomScene(so);
  // Square frame of RotationFromSquare: corners (-1,1), (1,1), (1,-1), (-1,-1) = world (-3,-3), (3,-3), (3,3),
  // (-3,3) / 3 with y flipped: R_world_square = diag(1, -1, -1).
  const Eigen::Matrix3d r_world_square = Eigen::Vector3d(1, -1, -1).asDiagonal();
  for (size_t j = 0; j < s.views.size(); ++j) {
    std::array<Eigen::Vector2d, 4> x;
    for (int k = 0; k < 4; ++k) x[k] = s.views[j].points.at(s.reference[k]);
    const auto r = RotationFromSquare(s.cameras[j].K, x);
    ASSERT_TRUE(r.has_value());
    EXPECT_LE((*r - s.cameras[j].R_camera_world * r_world_square).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace rigrecon::refplane
