// The capture daemon as a library class (the binary's main() only parses flags): one camera, one FrameSource,
// one TagDetector, one event loop.
//
// Event loop (STYLE.md "Services"): poll() over the source's fd (v4l2) or a timeout to the source's next due
// frame (file pacing, reopen backoff), the LCM fd (drained with handleTimeout(0)), a signal self-pipe
// (SIGINT/SIGTERM: clean exit; SIGHUP: reopen the JSON output and reload the detector) and a wake-up pipe for
// RequestStop(). Per frame: detect, fill tag_frame_t, publish on TAGS_<camera>, optionally write one JSON line.
// Every status_period_s: capture_status_t on CAPTURE_STATUS_<camera>.
//
// seq: 0 at start, +1 per frame slot read from the source, including frames that were lost (unreadable file,
// driver sequence gap), so a subscriber sees every loss as a gap.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "capture/frame_source.h"
#include "capture/tag_detector.h"
#include "common/percentiles.h"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::capture {

struct DaemonOptions {
  std::string camera_id;           // required, [A-Za-z0-9_-]+ (it is part of channel names)
  SourceOptions source;
  DetectorOptions detector;
  std::string lcm_url;             // "" = LCM's default (LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  std::string channel_prefix;      // channels: <prefix>TAGS_<camera><suffix>, <prefix>CAPTURE_STATUS_<camera><suffix>
  std::string channel_suffix;
  double status_period_s = 1.0;    // s, > 0
  bool once = false;               // file sources: exit after the last frame (otherwise stay up, "finished")
  std::string json_out;            // "" none, "-" stdout, else a file (truncated at start, reopened on SIGHUP)

  void Check() const;  // throws InputError
};

struct DaemonStats {
  int64_t frames = 0;      // frames read
  int64_t published = 0;   // tag_frame_t published
  int64_t dropped = 0;     // frames lost
  int64_t errors = 0;
  int64_t reopens = 0;
  int64_t next_seq = 0;
  int64_t status_published = 0;
  std::string state;
  std::string last_error;
};

class CaptureDaemon {
 public:
  // Opens the source named by options.source and the bus. Throws InputError for bad configuration.
  explicit CaptureDaemon(const DaemonOptions& options);
  // With a source made by the caller (tests, benchmarks).
  CaptureDaemon(const DaemonOptions& options, std::unique_ptr<FrameSource> source);
  ~CaptureDaemon();
  CaptureDaemon(const CaptureDaemon&) = delete;
  CaptureDaemon& operator=(const CaptureDaemon&) = delete;

  // Runs the event loop until SIGINT/SIGTERM on signal_fd (a SignalPipe), RequestStop(), or with `once` the end
  // of a file source. Returns the exit code (0).
  int Run(int signal_fd = -1);
  // Thread-safe and async-signal-safe: makes Run() return within one loop iteration.
  void RequestStop();
  // Called on SIGHUP to get new detector options (e.g. the rig YAML re-read); may throw InputError (logged,
  // the old detector is kept).
  void SetReloadCallback(std::function<DetectorOptions()> reload) { reload_ = std::move(reload); }

  // One frame through the whole path (detect, encode, publish, JSON). Public for benchmarks and tests.
  void ProcessFrame(const Frame& frame);
  void PublishStatus();
  // Reads from the source once and handles the result (what Run() does when the source is ready).
  // Returns false at the end of a file source.
  bool Step();
  void DrainBus();  // handleTimeout(0) until nothing is pending

  DaemonStats Stats() const;
  const std::string& TagsChannel() const { return tags_channel_; }
  const std::string& StatusChannel() const { return status_channel_; }
  bus::Bus& Bus() { return *bus_; }
  const FrameSource& Source() const { return *source_; }

 private:
  void OpenJsonOut(bool append);
  void WriteJson(const rigrecon::tag_frame_t& msg);
  void RecordError(const std::string& error);
  void Reload();
  std::string CurrentState() const;

  DaemonOptions options_;
  std::unique_ptr<FrameSource> source_;
  std::unique_ptr<TagDetector> detector_;
  std::unique_ptr<bus::Bus> bus_;
  std::string tags_channel_;
  std::string status_channel_;
  std::function<DetectorOptions()> reload_;
  std::FILE* json_ = nullptr;
  bool json_is_stdout_ = false;
  int wake_pipe_[2] = {-1, -1};

  // Counters (capture_status_t fields).
  int64_t seq_ = 0;
  int64_t frames_ = 0;
  int64_t published_ = 0;
  int64_t dropped_ = 0;
  int64_t errors_ = 0;
  int64_t status_seq_ = 0;
  int64_t frames_at_last_status_ = 0;
  int64_t last_status_monotonic_ = 0;
  int32_t width_ = 0;
  int32_t height_ = 0;
  bool ended_ = false;
  bool last_read_failed_ = false;
  std::string last_error_;
  int64_t last_error_utime_ = 0;
  RecentSamples detect_ms_{256};
  RecentSamples latency_ms_{256};
  Frame frame_;  // reused across reads (keeps the pixel buffer)
  rigrecon::tag_frame_t msg_;
};

}  // namespace rigrecon::capture
