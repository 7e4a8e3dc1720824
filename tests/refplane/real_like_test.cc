// The issue-13 real-like test: a tag rig rendered by rigrecon-synth's library (the `table` preset shortened: 4
// cameras 1.2-2.5 m away, radtan lenses with k1 ~ -0.3 and one equidistant fisheye, the reference tag and 3
// world tags of 15 cm on the table, a box with 20 cm tags), the observations as the renderer writes them
// (distorted corners with Gaussian noise, each camera's lens model in the file), through the whole metric path
// of docs/math.md §B.12-B.14: undistortion with the covariance into S's rows -> poses from the reference square ->
// weighted linear solve -> refinement in raw pixels through the lens. Scored against the refinement started from
// the truth: RMS within 1.02x, 3-D corner errors within 1.5x.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <unistd.h>

#include <Eigen/Dense>

#include "io/groundtruth.h"
#include "io/observations.h"
#include "refplane/refplane_metric_frame.h"
#include "refplane/refplane_reference.h"
#include "refplane/refplane_refinement.h"
#include "refplane/refplane_solver.h"
#include "refplane/refplane_weighting.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace rigrecon::refplane {
namespace {

namespace fs = std::filesystem;

int TagOf(const std::string& id) { return std::stoi(id.substr(0, id.find(':'))); }

struct Rig {
  io::Observations obs;
  io::GroundTruth gt;
  std::vector<View> raw;                            // one view per camera, raw (distorted) pixels
  std::map<std::string, Eigen::Vector3d> truth;     // every point of `raw`, in the reference tag's frame (m)
  std::map<std::string, Eigen::Matrix4d> T_camera_ref;  // truth
  std::array<std::string, 4> reference;
};

// One view per camera (the cameras are static and triggered together): the world tags as seen in the first
// frame, the box's corners at `object_frames` frames as distinct points "<id>@<utime>".
Rig MakeRig(double noise_px, const std::vector<int>& object_frames) {
  synth::SynthOptions so = synth::PresetOptions("table");
  so.duration_s = 1.0;
  so.observation_noise_px = noise_px;
  const fs::path dir = fs::temp_directory_path() / ("refplane_real_like_test_" + std::to_string(::getpid()));
  synth::WriteRig(so, dir.string(), /*images=*/false);
  Rig rig;
  rig.obs = io::ReadObservations((dir / "observations.json").string());
  rig.gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  fs::remove_all(dir);
  const int ref = rig.gt.reference_tag.value();
  std::array<Eigen::Vector3d, 4> corners;
  for (int k = 0; k < 4; ++k) {
    rig.reference[k] = std::to_string(ref) + ":" + std::to_string(k);
    corners[k] = rig.gt.world_points.at(rig.reference[k]);
  }
  const Eigen::Matrix4d T_ref_world = SquareTagFrame(corners).inverse();
  auto to_ref = [&](const Eigen::Vector3d& x) { return (T_ref_world * x.homogeneous()).head<3>().eval(); };
  std::map<std::string, std::vector<const io::ObservationFrame*>> frames;  // per camera, in order
  for (const io::ObservationFrame& f : rig.obs.frames) frames[f.camera].push_back(&f);
  std::map<int64_t, Eigen::Matrix4d> T_world_object;
  for (const io::TruthObjectFrame& f : rig.gt.object_frames) T_world_object[f.utime] = f.T_world_object;
  const std::set<int> object_tags(rig.gt.object_tag_ids.begin(), rig.gt.object_tag_ids.end());
  for (const io::TruthCamera& c : rig.gt.cameras) {
    View v;
    v.camera = c.id;
    for (const auto& [id, uv] : frames.at(c.id).front()->points) {
      if (object_tags.count(TagOf(id))) continue;
      v.points[id] = uv;
      rig.truth[id] = to_ref(rig.gt.world_points.at(id));
    }
    for (int f : object_frames) {
      const io::ObservationFrame& of = *frames.at(c.id).at(static_cast<std::size_t>(f));
      EXPECT_EQ(of.utime, frames.begin()->second.at(static_cast<std::size_t>(f))->utime) << "cameras not in step";
      for (const auto& [id, uv] : of.points) {
        if (!object_tags.count(TagOf(id))) continue;
        const std::string pid = id + "@" + std::to_string(of.utime);
        v.points[pid] = uv;
        const Eigen::Vector4d x = T_world_object.at(of.utime) * rig.gt.object_points.at(id).homogeneous();
        rig.truth[pid] = to_ref(x.head<3>());
      }
    }
    rig.raw.push_back(std::move(v));
    rig.T_camera_ref[c.id] = *c.T_camera_world * T_ref_world.inverse();
  }
  return rig;
}

// `like` with the true cameras (undistorted pixels of each lens' K) and points, in the reference frame.
RefPlaneResult TruthLike(const Rig& rig, const std::vector<View>& views, const RefPlaneResult& like) {
  RefPlaneResult r = like;
  for (ViewResult& v : r.views) {
    const Eigen::Matrix4d& T = rig.T_camera_ref.at(v.camera);
    const Eigen::Matrix3d K = *views[static_cast<std::size_t>(v.input_index)].K;
    v.P = K * T.topRows<3>();
    v.center = -T.topLeftCorner<3, 3>().transpose() * T.topRightCorner<3, 1>();
  }
  for (auto& [id, x] : r.points) x = rig.truth.at(id);
  return r;
}

// RMS 3-D error (m) of every point after the re-gauge onto the reference square (the published frame).
double PointRms(const Rig& rig, RefPlaneResult r, const ReferenceGeometry& g) {
  EXPECT_TRUE(RegaugeToReference(ReferenceWorldPoints(g), &r));
  double sum = 0;
  for (const auto& [id, x] : r.points) sum += (x - rig.truth.at(id)).squaredNorm();
  return std::sqrt(sum / std::max<std::size_t>(1, r.points.size()));
}

struct Path {
  RefPlaneResult linear, refined;
  RefineSummary refine;
  std::vector<View> views;
  LensWeightingSummary lens;
};

// The full path on the raw views: what rigrecon-solve refplane --metric --refine and the service do.
Path RunPath(const Rig& rig, const ReferenceGeometry& g) {
  Path p;
  const auto lenses = LensesFromObservations(rig.obs);
  EXPECT_EQ(lenses.size(), rig.raw.size()) << "every table camera has a distortion model";
  p.views = UndistortViews(rig.raw, lenses, LensWeightingOptions{}, &p.lens);
  const ReferenceCalibration cal = CalibrateFromReference(&p.views, rig.reference, g);
  EXPECT_TRUE(cal.ok) << cal.message;
  RefPlaneOptions o;
  o.metric = true;
  o.reference_world = ReferenceWorldPoints(g);
  p.linear = SolveRefPlane(p.views, rig.reference, o);
  p.refined = p.linear;
  RefineOptions ro;
  ro.max_iterations = 200;
  p.refine = RefineRefPlane(p.views, &p.refined, ro);
  return p;
}

std::vector<int> ObjectFrames() { return {0, 10, 20}; }

TEST(RefPlaneRealLike, NoiseFreeTableRigIsExactThroughTheLenses) {
  const Rig rig = MakeRig(0.0, ObjectFrames());
  const ReferenceGeometry g = SquareReference(rig.gt.world_tag_size);
  const Path p = RunPath(rig, g);
  ASSERT_TRUE(p.linear.ok()) << p.linear.message;
  EXPECT_EQ(p.linear.frame_kind, FrameKind::kMetric);
  EXPECT_EQ(p.linear.num_views_used, 4);
  const double err = PointRms(rig, p.linear, g);
  std::printf("noise-free: %d points, linear RMS 3-D error %.3g m, max noise gain %.3g\n", p.linear.num_points_used, err,
              p.lens.max_noise_gain);
  EXPECT_LT(err, 1e-9);
  EXPECT_GT(p.lens.max_noise_gain, 1.2);  // the lenses matter
}

TEST(RefPlaneRealLike, FisheyeTableRigReachesTheRefinementFromTruth) {
  const double sigma = 0.5;
  for (uint64_t frames_shift = 0; frames_shift < 2; ++frames_shift) {
    std::vector<int> frames = ObjectFrames();
    for (int& f : frames) f += static_cast<int>(5 * frames_shift);  // a second, different set of object points
    const Rig rig = MakeRig(sigma, frames);
    const ReferenceGeometry g = SquareReference(rig.gt.world_tag_size);
    const Path p = RunPath(rig, g);
    ASSERT_TRUE(IsRefinable(p.linear)) << p.linear.message;
    ASSERT_TRUE(p.refine.ok) << p.refine.message;
    RefPlaneResult from_truth = TruthLike(rig, p.views, p.linear);
    RefineOptions ro;
    ro.max_iterations = 200;
    const RefineSummary st = RefineRefPlane(p.views, &from_truth, ro);
    ASSERT_TRUE(st.ok) << st.message;
    const double err_lin = PointRms(rig, p.linear, g), err = PointRms(rig, p.refined, g);
    const double err_truth = PointRms(rig, from_truth, g);
    std::printf("sigma %.1f px, object frames from %d: %d views, %d points, %d observations; linear %s (%.3g px), "
                "refined %s: raw RMS %.4f px (from truth %.4f, ratio %.5f); 3-D RMS %.2f mm (linear %.2f mm, from "
                "truth %.2f mm, ratio %.3f); %d + %d iterations\n",
                sigma, frames[0], p.refined.num_views_used, p.refined.num_points_used, p.refined.num_observations_used,
                StatusName(p.refine.status_before), p.refine.rms_before_px, p.refined.status_name(),
                p.refine.rms_after_px, st.rms_after_px, p.refine.rms_after_px / st.rms_after_px, 1000 * err,
                1000 * err_lin, 1000 * err_truth, err / err_truth, p.refine.iterations, st.iterations);
    EXPECT_EQ(p.refined.status, Status::kOk) << p.refined.message;
    EXPECT_LE(p.refine.rms_after_px, 1.02 * st.rms_after_px);
    EXPECT_LE(err, 1.5 * err_truth);
    // The raw-pixel RMS is at the noise floor: sqrt(2) sigma sqrt(1 - dof / (2 N)) < sqrt(2) sigma.
    EXPECT_LT(p.refine.rms_after_px, std::sqrt(2.0) * sigma);
  }
}

}  // namespace
}  // namespace rigrecon::refplane
