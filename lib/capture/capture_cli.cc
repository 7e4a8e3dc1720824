#include "capture/capture_cli.h"

#include <signal.h>

#include <cstdio>
#include <exception>
#include <filesystem>

#include <CLI/CLI.hpp>

#include "capture/signal_pipe.h"
#include "common/check.h"
#include "common/cli_main.h"
#include "common/logging.h"
#include "config/rig_config.h"

namespace rigrecon::capture {
namespace {

constexpr const char* kDescription =
    "rigrecon-capture: one camera -> AprilTag detections on the LCM bus.\n"
    "Publishes rigrecon::tag_frame_t per frame on <prefix>TAGS_<camera><suffix> and rigrecon::capture_status_t\n"
    "every status period on <prefix>CAPTURE_STATUS_<camera><suffix>. Settings: defaults < --config rig YAML <\n"
    "flags. Exit codes: 0 done, 2 bad configuration. SIGINT/SIGTERM stop, SIGHUP reopens --json-out and\n"
    "reloads the detector from --config.";

// Every flag, bound to storage that is applied only when the flag was given (so flags override the YAML).
struct Flags {
  std::string camera, backend, source, device, timestamps, rate, pixel_format, lcm_url, prefix, suffix, json_out;
  std::string config, log_level = "info", family;
  double fps = 0, decimate = 2, sigma = 0, sharpening = 0.25, min_margin = 0, status_period = 1;
  int width = 640, height = 480, threads = 1, refine_edges = 1, max_hamming = 2, buffers = 4;
  bool once = false, loop = false;
  int64_t shift_utime = 0;
};

void AddFlags(CLI::App& app, Flags& f) {
  SetCliExample(app, "rigrecon-capture --config demo-out/rig/rig.yaml --camera cam0 --rate max --once --json-out -");
  app.add_option("--camera", f.camera, "camera id (channel TAGS_<camera>; with --config: the camera to run)");
  app.add_option("--backend", f.backend, "images | video | v4l2 (default images)");
  app.add_option("--source", f.source, "folder or glob of PNG/JPEG (images), video file (video), device (v4l2)");
  app.add_option("--device", f.device, "v4l2 device path (same as --source with --backend v4l2)");
  app.add_option("--timestamps", f.timestamps, "images: file with one utime (µs) per line, in file order");
  app.add_option("--fps", f.fps, "file backends without timestamps: playback rate (images default 30, video "
                                 "the file's); v4l2: requested frame rate");
  app.add_option("--rate", f.rate, "file backends: realtime (recorded rate, default) | max (as fast as possible)");
  app.add_option("--shift-utime", f.shift_utime,
                 "images with timestamps, realtime: add this many µs to every recorded utime and pace on the system "
                 "clock (several daemons with the same shift play one recording in step; a restarted one resumes)");
  app.add_flag("--loop", f.loop, "file backends: start again after the last frame");
  app.add_flag("--once", f.once, "file backends: exit 0 after the last frame (otherwise stay up, 'finished')");
  app.add_option("--width", f.width, "v4l2: requested width (px, default 640)");
  app.add_option("--height", f.height, "v4l2: requested height (px, default 480)");
  app.add_option("--pixel-format", f.pixel_format, "v4l2: GREY | YUYV (default) | MJPG");
  app.add_option("--buffers", f.buffers, "v4l2: mmap buffers (default 4)");
  app.add_option("--family", f.family, "tag family (default tag36h11)");
  app.add_option("--decimate", f.decimate, "quad_decimate (default 2)");
  app.add_option("--sigma", f.sigma, "quad_sigma, px (default 0)");
  app.add_option("--refine-edges", f.refine_edges, "refine_edges 0|1 (default 1)");
  app.add_option("--sharpening", f.sharpening, "decode_sharpening (default 0.25)");
  app.add_option("--threads", f.threads, "detector threads (default 1)");
  app.add_option("--max-hamming", f.max_hamming, "drop detections with more corrected bits (default 2, libapriltag's own)");
  app.add_option("--min-margin", f.min_margin, "drop detections with a smaller decision margin (default 0)");
  app.add_option("--lcm-url", f.lcm_url, "LCM URL (default: the rig YAML's, else LCM's default)");
  app.add_option("--channel-prefix", f.prefix, "channel name prefix");
  app.add_option("--channel-suffix", f.suffix, "channel name suffix");
  app.add_option("--status-period", f.status_period, "s between capture_status_t messages (default 1)");
  app.add_option("--json-out", f.json_out, "also write one JSON line per frame to FILE ('-' = stdout)");
  app.add_option("--config", f.config, "rig YAML (docs/formats.md): camera, detector and LCM settings");
  app.add_option("--log-level", f.log_level, "trace | debug | info | warn | error | off (default info)");
}

bool Given(const CLI::App& app, const char* name) { return app.count(name) > 0; }

// Rig YAML -> daemon options for one camera (before the flags are applied).
void ApplyRigConfig(const config::RigConfig& rig, const std::string& camera_id, DaemonOptions* o) {
  const config::CameraConfig* cam = rig.FindCamera(camera_id);
  if (cam == nullptr) {
    std::string known;
    for (const auto& c : rig.cameras) known += (known.empty() ? "" : ", ") + c.id;
    throw InputError("camera '" + camera_id + "' is not in " + rig.path + " (cameras: " + known + ")");
  }
  o->camera_id = cam->id;
  o->source.backend = cam->backend;
  o->source.source = cam->source;
  o->source.timestamps = cam->timestamps;
  o->source.fps = cam->fps;
  o->source.rate = ParseRate(cam->rate);
  o->source.loop = cam->loop;
  o->source.width = cam->width;
  o->source.height = cam->height;
  o->source.pixel_format = cam->pixel_format;
  o->detector = rig.detector;
  o->lcm_url = rig.lcm.url;
  o->channel_prefix = rig.lcm.channel_prefix;
  o->channel_suffix = rig.lcm.channel_suffix;
}

// The detector flags given on the command line, applied over `o`.
void ApplyDetectorFlags(const CLI::App& app, const Flags& f, DetectorOptions* o) {
  if (Given(app, "--family")) o->family = f.family;
  if (Given(app, "--decimate")) o->quad_decimate = f.decimate;
  if (Given(app, "--sigma")) o->quad_sigma = f.sigma;
  if (Given(app, "--refine-edges")) {
    if (f.refine_edges != 0 && f.refine_edges != 1) throw InputError("--refine-edges must be 0 or 1");
    o->refine_edges = f.refine_edges == 1;
  }
  if (Given(app, "--sharpening")) o->decode_sharpening = f.sharpening;
  if (Given(app, "--threads")) o->nthreads = f.threads;
  if (Given(app, "--max-hamming")) o->max_hamming = f.max_hamming;
  if (Given(app, "--min-margin")) o->min_decision_margin = f.min_margin;
}

}  // namespace

CaptureCommandLine ParseCaptureCommandLine(const std::vector<std::string>& args) {
  CLI::App app{kDescription, "rigrecon-capture"};
  Flags f;
  AddFlags(app, f);
  std::vector<std::string> reversed(args.rbegin(), args.rend() - (args.empty() ? 0 : 1));
  app.parse(reversed);

  CaptureCommandLine cl;
  cl.log_level = f.log_level;
  cl.config_path = f.config;
  DaemonOptions& o = cl.options;
  if (!f.config.empty()) {
    if (f.camera.empty()) throw InputError("--config needs --camera to say which camera of the rig to run");
    ApplyRigConfig(config::LoadRigConfig(f.config), f.camera, &o);
  }
  if (Given(app, "--camera")) o.camera_id = f.camera;
  if (Given(app, "--backend")) o.source.backend = f.backend;
  if (Given(app, "--source")) o.source.source = f.source;
  if (Given(app, "--device")) {
    if (Given(app, "--source") && f.source != f.device) throw InputError("--device and --source disagree");
    o.source.source = f.device;
    if (!Given(app, "--backend") && f.config.empty()) o.source.backend = "v4l2";
  }
  if (Given(app, "--timestamps")) o.source.timestamps = f.timestamps;
  if (Given(app, "--fps")) o.source.fps = f.fps;
  if (Given(app, "--rate")) o.source.rate = ParseRate(f.rate);
  if (Given(app, "--loop")) o.source.loop = f.loop;
  if (Given(app, "--shift-utime")) o.source.shift_utime = f.shift_utime;
  if (Given(app, "--width")) o.source.width = f.width;
  if (Given(app, "--height")) o.source.height = f.height;
  if (Given(app, "--pixel-format")) o.source.pixel_format = f.pixel_format;
  if (Given(app, "--buffers")) o.source.v4l2_buffers = f.buffers;
  ApplyDetectorFlags(app, f, &o.detector);
  if (Given(app, "--lcm-url")) o.lcm_url = f.lcm_url;
  if (Given(app, "--channel-prefix")) o.channel_prefix = f.prefix;
  if (Given(app, "--channel-suffix")) o.channel_suffix = f.suffix;
  if (Given(app, "--status-period")) o.status_period_s = f.status_period;
  if (Given(app, "--json-out")) o.json_out = f.json_out;
  o.once = f.once;
  if (o.camera_id.empty()) throw InputError("--camera is required");
  o.Check();
  return cl;
}

int RunCaptureMain(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  try {
    CaptureCommandLine cl;
    try {
      cl = ParseCaptureCommandLine(args);
    } catch (const CLI::ParseError& e) {
      CLI::App app{kDescription, "rigrecon-capture"};
      Flags f;
      AddFlags(app, f);
      return CliParseErrorExit(app, e, "rigrecon-capture");
    }
    SetLogLevel(cl.log_level);
    const int signal_fd = SignalPipe::Install({SIGINT, SIGTERM, SIGHUP});
    ::signal(SIGPIPE, SIG_IGN);
    CaptureDaemon daemon(cl.options);
    if (!cl.config_path.empty()) {
      // SIGHUP: re-read the rig YAML's detector section; the detector flags still win.
      daemon.SetReloadCallback([args, path = cl.config_path]() {
        CLI::App app{kDescription, "rigrecon-capture"};
        Flags f;
        AddFlags(app, f);
        std::vector<std::string> reversed(args.rbegin(), args.rend() - 1);
        app.parse(reversed);
        const config::RigConfig rig = config::LoadRigConfig(path);
        DetectorOptions d = rig.detector;
        ApplyDetectorFlags(app, f, &d);
        d.Check();
        return d;
      });
    }
    return daemon.Run(signal_fd);
  } catch (const InputError& e) {
    std::fprintf(stderr, "rigrecon-capture: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rigrecon-capture: internal error: %s\n", e.what());
    return 3;
  }
}

}  // namespace rigrecon::capture
