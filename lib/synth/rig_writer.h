// rigrecon-synth's library: renders a whole rig into a folder (docs/formats.md for every file):
//   DIR/<cam>/frame_%06d.png   8-bit grey, lossless; the number is the frame index (gaps = dropped frames)
//   DIR/<cam>/timestamps.txt   one utime (µs, camera clock = world exposure time + clock offset) per line,
//                              in file order, only for frames that exist
//   DIR/<cam>.yaml             OpenCV calibration YAML (camera_matrix, distortion_model, distortion_coefficients)
//   DIR/<cam>.avi | .mkv       optional video of the same frames (MJPG lossy | FFV1 lossless)
//   DIR/groundtruth.json       rigrecon.groundtruth/1
//   DIR/observations.json      rigrecon.observations/1: exact projections of every visible point (scene.h
//                              VisiblePoints), optional Gaussian noise, utimes on each camera's clock
//   DIR/rig.yaml               rig configuration that runs the pipeline on the images
//   DIR/synth_info.json        what was rendered: options, per-camera geometry and affine-model residuals
// Every file is a deterministic function of the options (timings are only in the returned summary).
#pragma once

#include <string>
#include <vector>

#include "io/groundtruth.h"
#include "io/observations.h"
#include "synth/scene.h"

namespace rigrecon::synth {

struct RenderSummary {
  int cameras = 0;
  int frames_per_camera = 0;
  int images_written = 0;
  int frames_dropped = 0;
  int observed_points = 0;            // entries in observations.json
  std::vector<double> affine_rms_px;  // per camera: RMS of its best affine approximation (AffineApproximation)
  double scene_seconds = 0;           // building the scene, backgrounds, ground truth
  double render_seconds = 0;          // rendering and writing the images (wall clock)
  double total_seconds = 0;
};

// dropped[cam][frame]: deterministic in the seed; all false when drop_probability = 0.
std::vector<std::vector<bool>> DropPattern(const Scene& scene);

io::GroundTruth MakeGroundTruth(const Scene& scene);
io::Observations MakeObservations(const Scene& scene, const std::vector<std::vector<bool>>& dropped);
// rig.yaml text; `lcm_url` defaults to loopback-only multicast (ttl=0).
std::string MakeRigYaml(const Scene& scene, const std::string& name);

// Renders and writes everything above into `out_dir` (created; stale frame_*.png of a camera folder are
// removed first). Throws InputError for bad options or an unwritable folder. `images = false` writes only
// the JSON/YAML files (no PNG, no video).
RenderSummary WriteRig(const SynthOptions& options, const std::string& out_dir, bool images = true);

}  // namespace rigrecon::synth
