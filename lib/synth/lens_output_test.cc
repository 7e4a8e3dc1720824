// The table preset's lens distortion reaches every file rigrecon-synth writes, consistently: the OpenCV
// calibration files read back (through the rig YAML's `intrinsics:`) as the cameras' models in rigrecon's
// pixel convention, observations.json carries the same models, and every observed point is the ground truth
// projected through groundtruth.json's camera (K, distortion, T_camera_world) to 1e-9 px.
#include <filesystem>

#include <gtest/gtest.h>

#include "camera/camera_model.h"
#include "config/rig_config.h"
#include "io/groundtruth.h"
#include "io/observations.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace rigrecon::synth {
namespace {

namespace fs = std::filesystem;

TEST(LensOutput, TablePresetFilesAgreeOnTheLenses) {
  SynthOptions o = PresetOptions("table");
  o.duration_s = 0.5;
  o.progress = false;
  const fs::path dir = fs::temp_directory_path() / ("rigrecon_lens_output_" + std::to_string(::getpid()));
  WriteRig(o, dir.string(), /*images=*/false);
  const Scene scene = BuildScene(o);

  const config::RigConfig rig = config::LoadRigConfig((dir / "rig.yaml").string());
  const io::Observations obs = io::ReadObservations((dir / "observations.json").string());
  const io::GroundTruth gt = io::ReadGroundTruth((dir / "groundtruth.json").string());
  ASSERT_EQ(rig.cameras.size(), 4u);
  int equidistant = 0;
  for (size_t k = 0; k < 4; ++k) {
    const camera::CameraModel expected = scene.cameras[k].FileModel();
    ASSERT_TRUE(expected.HasDistortion());
    equidistant += expected.distortion.model == camera::DistortionModel::kEquidistant;
    ASSERT_TRUE(rig.cameras[k].model.has_value());
    EXPECT_EQ(*rig.cameras[k].model, expected) << scene.cameras[k].id;
    ASSERT_TRUE(obs.cameras[k].Model().has_value());
    EXPECT_EQ(*obs.cameras[k].Model(), expected);
    EXPECT_EQ(gt.cameras[k].distortion, expected.distortion);
    // rigrecon's convention in the JSON files: cx = OpenCV's + 0.5.
    EXPECT_EQ(expected.K[2], scene.cameras[k].K[2] + 0.5);
  }
  EXPECT_EQ(equidistant, 1);

  std::map<int64_t, Eigen::Matrix4d> T_world_object;
  for (const auto& f : gt.object_frames) T_world_object[f.utime] = f.T_world_object;
  int checked = 0;
  double max_err = 0;
  for (const auto& f : obs.frames) {
    const io::TruthCamera* tc = gt.FindCamera(f.camera);
    ASSERT_NE(tc, nullptr);
    camera::CameraModel cam;
    cam.K = {(*tc->K)[0], (*tc->K)[1], (*tc->K)[2], (*tc->K)[3]};
    cam.distortion = tc->distortion;
    const Eigen::Matrix4d& T_wo = T_world_object.at(f.utime - tc->clock_offset_us);
    for (const auto& [id, uv] : f.points) {
      Eigen::Vector4d X;
      if (gt.object_points.count(id)) {
        X = T_wo * gt.object_points.at(id).homogeneous();
      } else {
        X = gt.world_points.at(id).homogeneous();
      }
      const Eigen::Vector3d X_c = (*tc->T_camera_world * X).head<3>();
      max_err = std::max(max_err, (cam.Project(X_c) - uv).norm());
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_LT(max_err, 1e-9);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rigrecon::synth
