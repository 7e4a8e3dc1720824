// rigrecon-synth: renders a synthetic rig (images, ground truth, observations, rig.yaml) into a folder.
//   rigrecon-synth --out DIR [--seed N] [--preset default|small|wide] [option flags, see --help]
// The preset sets every option first; the flags given override it. All work is in lib/synth (rig_writer.h).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "common/check.h"
#include "common/logging.h"
#include "synth/rig_writer.h"
#include "synth/scene.h"

namespace {

// The preset decides the defaults of every other flag, so it is read before CLI11 binds them.
std::string PresetFromArgs(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--preset") == 0 && i + 1 < argc) return argv[i + 1];
    if (std::strncmp(argv[i], "--preset=", 9) == 0) return argv[i] + 9;
  }
  return "default";
}

}  // namespace

int main(int argc, char** argv) {
  using rigrecon::synth::SynthOptions;
  try {
    const std::string preset = PresetFromArgs(argc, argv);
    SynthOptions o = rigrecon::synth::PresetOptions(preset);
    CLI::App app{"rigrecon-synth: render a synthetic AprilTag rig with exact ground truth"};
    std::string out, preset_flag = preset, motion = rigrecon::synth::MotionTypeName(o.motion), log_level = "info";
    bool no_reference = !o.reference_tag, quiet = false, no_images = false;
    app.add_option("--out", out, "output folder")->required();
    app.add_option("--preset", preset_flag, "default (demo rig), small (quick, for tests), wide (perspective), table (near rig, lens distortion)")
        ->capture_default_str();
    app.add_option("--seed", o.seed, "random seed (cameras, phases, texture, noise, drops)")->capture_default_str();
    app.add_option("--width", o.width, "image width, px")->capture_default_str();
    app.add_option("--height", o.height, "image height, px")->capture_default_str();
    app.add_option("--fps", o.fps, "frames per second")->capture_default_str();
    app.add_option("--duration", o.duration_s, "seconds")->capture_default_str();
    app.add_option("--start-utime", o.start_utime, "world time of the first exposure, µs")->capture_default_str();
    app.add_option("--phase-jitter", o.exposure_phase_jitter,
                   "unsynchronised exposures: camera phases uniform in [0, x/fps)")->capture_default_str();
    app.add_option("--supersample", o.supersample, "samples per pixel per axis")->capture_default_str();
    app.add_option("--blur", o.blur_sigma_px, "Gaussian blur sigma, px")->capture_default_str();
    app.add_option("--image-noise", o.image_noise_sigma, "Gaussian pixel noise sigma, grey levels")->capture_default_str();
    app.add_option("--noise", o.observation_noise_px, "Gaussian noise on observations.json points, px")
        ->capture_default_str();
    app.add_option("--drop", o.drop_probability, "probability that a camera frame is dropped")->capture_default_str();
    app.add_option("--clock-offsets", o.clock_offsets_us, "per-camera clock offsets, µs (one per camera)")
        ->delimiter(',');
    app.add_option("--random-clock-offset", o.random_clock_offset_us,
                   "without --clock-offsets: offsets uniform in [-x, x] µs")->capture_default_str();
    app.add_option("--cameras", o.num_cameras, "number of cameras")->capture_default_str();
    app.add_option("--distance", o.camera_distance, "camera distance to the scene centre, m")->capture_default_str();
    app.add_option("--elevation-min", o.elevation_min_deg, "deg above the ground")->capture_default_str();
    app.add_option("--elevation-max", o.elevation_max_deg, "deg above the ground")->capture_default_str();
    app.add_option("--roll", o.roll_max_deg, "max random roll, deg")->capture_default_str();
    app.add_option("--focal", o.focal_px, "focal length, px (0 = fit the scene to the image)")->capture_default_str();
    app.add_option("--fill", o.fill, "auto focal: fraction of the half image the scene spans")->capture_default_str();
    app.add_option("--family", o.family, "tag family")->capture_default_str();
    app.add_option("--box-size", o.box_size, "box footprint edge, m")->capture_default_str();
    app.add_option("--box-height", o.box_height, "box height, m")->capture_default_str();
    app.add_option("--object-tag-size", o.object_tag_size, "box tags' border square, m")->capture_default_str();
    app.add_flag("--no-reference-tag", no_reference, "no reference tag on the ground");
    app.add_option("--reference-id", o.reference_tag_id, "reference tag id")->capture_default_str();
    app.add_option("--world-tags", o.num_world_tags, "number of static world tags")->capture_default_str();
    app.add_option("--world-tag-size", o.world_tag_size, "ground tags' border square, m")->capture_default_str();
    app.add_option("--motion", motion, "lissajous | circle | turntable | translation | line")->capture_default_str();
    app.add_option("--amplitude-x", o.amplitude_x, "translation amplitude along x, m")->capture_default_str();
    app.add_option("--amplitude-y", o.amplitude_y, "translation amplitude along y, m")->capture_default_str();
    app.add_option("--angle-amplitude", o.angle_amplitude, "angle sweep amplitude, rad")->capture_default_str();
    app.add_option("--motion-period", o.motion_period_s, "base period of the motion, s")->capture_default_str();
    app.add_option("--video", o.video, "none | avi (MJPG) | mkv (FFV1, lossless)")->capture_default_str();
    app.add_option("--png-compression", o.png_compression, "0-9 (lossless at every level)")->capture_default_str();
    app.add_option("--threads", o.threads, "rendering threads")->capture_default_str();
    app.add_flag("--no-images", no_images, "write only the JSON and YAML files");
    app.add_flag("--quiet", quiet, "no progress lines");
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")->capture_default_str();
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      return app.exit(e);
    }
    rigrecon::SetLogLevel(log_level);
    o.motion = rigrecon::synth::ParseMotionType(motion);
    o.reference_tag = !no_reference;
    o.progress = !quiet;
    const auto summary = rigrecon::synth::WriteRig(o, out, !no_images);
    if (!quiet) {
      std::printf("rigrecon-synth: %d cameras x %d frames, %d images, %d dropped, %d observed points; "
                  "affine model RMS px:", summary.cameras, summary.frames_per_camera, summary.images_written,
                  summary.frames_dropped, summary.observed_points);
      for (double r : summary.affine_rms_px) std::printf(" %.3f", r);
      std::printf("; %.1f s\n", summary.total_seconds);
    }
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "rigrecon-synth: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigrecon-synth: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
