// Renderer accuracy: on noise-free renders libapriltag finds every detectable tag, and its corners lie within
// 0.1 px (median) / 0.5 px (max) of the ground-truth projections. This pins the pixel conventions (scene.h):
// the renders and ground truth put the centre of the top-left pixel at (0, 0); libapriltag 3.3.0 reports
// corners half a pixel further (its top-left pixel centre is (0.5, 0.5)), so detections are compared after
// subtracting kApriltagPixelOffset, and the test also checks that the raw detections miss the bound (a
// renderer or ground truth off by half a pixel fails here). A renderer-only test checks the anti-aliased edge
// positions directly, independent of libapriltag.
#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "synth/render.h"
#include "synth/scene.h"
#include "synth/test_util.h"

namespace rigrecon::synth {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// "Large enough" (scene.h DetectableTags: every edge and the width across it): libapriltag must find every tag
// of at least kMinFoundPx; corner accuracy is bounded on tags of at least kMinAccuratePx. Between the two,
// libapriltag's own corners on sheared ~30 px tags at quad_decimate 2 reach 0.5-0.75 px (the renderer's edges
// are exact to 0.01 px, RenderedEdges below): those corners are reported, not bounded.
constexpr double kMinFoundPx = 25;
constexpr double kMinAccuratePx = 35;

const Eigen::Vector2d kOffset(kApriltagPixelOffset, kApriltagPixelOffset);

struct Stats {
  std::vector<double> err, err_raw, err_center, err_oblique;
  int detections = 0, expected = 0, missed = 0;
};

void CheckScene(const SynthOptions& options, double decimate, int frame_step, Stats* st) {
  const Scene scene = BuildScene(options);
  std::set<int> scene_ids;
  for (const auto* tags : {&scene.object_tags, &scene.world_tags}) {
    for (const auto& t : *tags) scene_ids.insert(t.id);
  }
  for (int cam = 0; cam < static_cast<int>(scene.cameras.size()); ++cam) {
    CameraRenderer renderer(scene, cam);
    const SynthCamera& c = scene.cameras[cam];
    for (int f = 0; f < options.NumFrames(); f += frame_step) {
      const Eigen::Isometry3d T = scene.PoseAt(scene.ExposureUtime(cam, f)).T_world_object();
      const cv::Mat img = renderer.Render(T);
      const auto dets = testing::Detect(img, decimate, options.family);
      const auto truth = testing::WorldPoints(scene, T);
      const auto visible = VisiblePoints(scene, cam, T);
      const std::vector<int> detectable = DetectableTags(scene, cam, T, kMinFoundPx);
      const std::vector<int> accurate = DetectableTags(scene, cam, T, kMinAccuratePx);
      std::set<int> found;
      for (const auto& d : dets) {
        SCOPED_TRACE(c.id + " frame " + std::to_string(f) + " tag " + std::to_string(d.id));
        ASSERT_TRUE(scene_ids.count(d.id)) << "detected a tag that is not in the scene";
        const bool large = std::find(detectable.begin(), detectable.end(), d.id) != detectable.end();
        if (large) {
          EXPECT_EQ(d.hamming, 0);  // (tags seen nearly edge-on can decode with bit errors)
        }
        EXPECT_TRUE(visible.count(PointId(d.id, 4)) || visible.count(PointId(d.id, 0)))
            << "detected a tag that faces away or is hidden";
        found.insert(d.id);
        ++st->detections;
        // Accuracy over the detectable tags; libapriltag also finds some tags seen almost edge-on, less exactly.
        const bool required = std::find(accurate.begin(), accurate.end(), d.id) != accurate.end();
        for (int k = 0; k < 5; ++k) {
          Eigen::Vector2d uv;
          ASSERT_TRUE(c.ProjectWorld(truth.at(PointId(d.id, k)), &uv));
          const Eigen::Vector2d got = k < 4 ? d.corners[k] : d.center;
          if (!required) {
            if (k < 4) st->err_oblique.push_back((got - (uv + kOffset)).norm());
          } else if (k < 4) {
            st->err_raw.push_back((got - uv).norm());
            st->err.push_back((got - (uv + kOffset)).norm());
          } else {
            st->err_center.push_back((got - (uv + kOffset)).norm());
          }
        }
      }
      for (int id : detectable) {
        ++st->expected;
        if (!found.count(id)) {
          ++st->missed;
          ADD_FAILURE() << c.id << " frame " << f << ": detectable tag " << id << " not found";
        }
      }
    }
  }
}

void ExpectAccurate(const Stats& st, double median_bound_px = 0.1) {
  ASSERT_GT(st.detections, 0);
  EXPECT_GT(st.expected, 0);
  EXPECT_EQ(st.missed, 0);
  const double med = Median(st.err), mx = *std::max_element(st.err.begin(), st.err.end());
  const double med_c = Median(st.err_center), mx_c = *std::max_element(st.err_center.begin(), st.err_center.end());
  ::testing::Test::RecordProperty("corner_median_px", std::to_string(med));
  ::testing::Test::RecordProperty("corner_max_px", std::to_string(mx));
  std::printf("  %d detections (%d required): corner error median %.4f px, max %.4f px; centre median %.4f, max %.4f;"
              " raw libapriltag (no offset): median %.3f\n",
              st.detections, st.expected, med, mx, med_c, mx_c, Median(st.err_raw));
  if (!st.err_oblique.empty()) {
    std::printf("  %zu corners of tags below the size bound: median %.4f px, max %.4f px\n", st.err_oblique.size(),
                Median(st.err_oblique), *std::max_element(st.err_oblique.begin(), st.err_oblique.end()));
  }
  EXPECT_LT(med, median_bound_px);
  EXPECT_LT(mx, 0.5);
  EXPECT_LT(mx_c, 0.5);
  // The bound pins the convention: libapriltag's raw corners (half a pixel off) fail it.
  EXPECT_GT(Median(st.err_raw), 0.5);
}

TEST(RenderAccuracy, NearAffineRigDecimate2) {
  Stats st;
  CheckScene(PresetOptions("small"), 2.0, 2, &st);
  ExpectAccurate(st);
}

TEST(RenderAccuracy, NearAffineRigDecimate1) {
  SynthOptions o = PresetOptions("small");
  o.seed = 7;
  Stats st;
  CheckScene(o, 1.0, 4, &st);
  ExpectAccurate(st);
}

TEST(RenderAccuracy, WideLensPerspectiveRig) {
  SynthOptions o = PresetOptions("wide");
  o.duration_s = 1;
  Stats st;
  CheckScene(o, 2.0, 1, &st);
  ExpectAccurate(st);
}

// Lens distortion (render_lens.cc). First the inverse mapping itself: the table rig's cameras with a radtan
// lens whose coefficients are all zero take the lens path (ideal render, unproject every sample, resample) and
// must be as accurate as the pinhole renders (measured: median 0.086 px, max 0.13; pinhole path 0.084, 0.16).
TEST(RenderAccuracy, LensPathWithoutDistortionIsExact) {
  SynthOptions o = PresetOptions("table");
  o.duration_s = 0.4;
  for (auto& d : o.distortions) d = {camera::DistortionModel::kRadTan, {0, 0, 0, 0}};
  Stats st;
  CheckScene(o, 2.0, 3, &st);
  ExpectAccurate(st);
}

// Then the table rig's real lenses (radtan k1 ≈ -0.3, one equidistant fisheye): detected corners against the
// true points projected through the lens. Measured median 0.110 px, max 0.31 px: libapriltag fits straight
// lines to the tag's edges, which the lens bends (by up to ~0.1 px over a 40 px edge near the image border),
// so the median bound is 0.15 here; the max bound stays 0.5 px.
TEST(RenderAccuracy, TableRigThroughLensDistortion) {
  SynthOptions o = PresetOptions("table");
  o.duration_s = 0.4;
  Stats st;
  CheckScene(o, 2.0, 3, &st);
  ExpectAccurate(st, /*median_bound_px=*/0.15);
}

TEST(RenderAccuracy, OtherFamily) {
  SynthOptions o = PresetOptions("small");
  o.family = "tag25h9";
  o.duration_s = 1;
  Stats st;
  CheckScene(o, 2.0, 1, &st);
  ExpectAccurate(st);
}

// The renderer alone: a ground tag seen straight from above (through a hand-placed camera), its left border
// edge at known sub-pixel positions and slants; the edge position recovered from the pixel values of one row
// (white coverage, pixel x covering [x - 1/2, x + 1/2]) must match the projection.
TEST(RenderAccuracy, RenderedEdgesAreAtTheProjectedPositions) {
  SynthOptions o = PresetOptions("small");
  o.num_world_tags = 0;
  Scene scene = BuildScene(o);
  SynthTag& tag = scene.world_tags[0];
  tag.T_parent_tag = Eigen::Isometry3d::Identity();
  tag.T_parent_tag.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // face up, tag x = world x
  SynthCamera& c = scene.cameras[0];
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.translation() = Eigen::Vector3d(100, 100, 0);  // box out of sight
  double max_err = 0, max_err_half = 0;
  for (double slant = 0; slant < 0.08; slant += 0.05) {
    for (double shift = 0; shift < 1.0; shift += 0.125) {
      c.T_camera_world = Eigen::Isometry3d::Identity();
      c.T_camera_world.linear() = Eigen::AngleAxisd(slant, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                  Eigen::Vector3d(1, -1, -1).asDiagonal();  // looking straight down
      c.T_camera_world.translation() = -c.T_camera_world.linear() * Eigen::Vector3d(0, 0, 2);
      c.K = Eigen::Vector4d(600, 600, 320 + shift, 240);
      CameraRenderer renderer(scene, 0);
      const cv::Mat img = renderer.Render(away);
      Eigen::Vector2d p0, p3;
      ASSERT_TRUE(c.ProjectWorld(tag.T_parent_tag * tag.PointInTag(0), &p0));
      ASSERT_TRUE(c.ProjectWorld(tag.T_parent_tag * tag.PointInTag(3), &p3));
      const int row = 240;
      const double t = (row - p3.y()) / (p0.y() - p3.y());
      const double edge = p3.x() + t * (p0.x() - p3.x());  // white ring to the left, black border to the right
      const int x0 = static_cast<int>(std::floor(edge)) - 4, x1 = x0 + 9;
      double white = 0;
      for (int x = x0; x <= x1; ++x) white += (img.at<uint8_t>(row, x) - kTagBlack) / double(kTagWhite - kTagBlack);
      max_err = std::max(max_err, std::abs(x0 - 0.5 + white - edge));
      max_err_half = std::max(max_err_half, std::abs(x0 + white - edge));
    }
  }
  std::printf("  rendered edge position error: max %.4f px\n", max_err);
  EXPECT_LT(max_err, 0.02);
  EXPECT_GT(max_err_half, 0.45);  // the same measurement in the other convention is half a pixel off
}

}  // namespace
}  // namespace rigrecon::synth
