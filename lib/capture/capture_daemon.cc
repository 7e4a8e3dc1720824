#include "capture/capture_daemon.h"
#include "io/json_util.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "capture/signal_pipe.h"
#include "common/check.h"
#include "common/logging.h"
#include "common/time.h"

namespace rigrecon::capture {
namespace {

bool ValidCameraId(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(),
                     [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-'; });
}

}  // namespace

void DaemonOptions::Check() const {
  if (!ValidCameraId(camera_id)) {
    throw InputError("camera id '" + camera_id + "' must be 1..64 characters of [A-Za-z0-9_-] (--camera)");
  }
  source.Check();
  detector.Check();
  if (!(status_period_s > 0) || !std::isfinite(status_period_s)) {
    throw InputError("status period must be > 0 s");
  }
}

CaptureDaemon::CaptureDaemon(const DaemonOptions& options)
    : CaptureDaemon(options, (options.Check(), MakeFrameSource(options.source))) {}

CaptureDaemon::CaptureDaemon(const DaemonOptions& options, std::unique_ptr<FrameSource> source)
    : options_(options), source_(std::move(source)) {
  options_.Check();
  RIGRECON_CHECK(source_ != nullptr);
  detector_ = std::make_unique<TagDetector>(options_.detector);
  bus_ = std::make_unique<bus::Bus>(options_.lcm_url);  // throws InputError
  const bus::ChannelNames names{options_.channel_prefix, options_.channel_suffix};
  tags_channel_ = names.Tags(options_.camera_id);
  status_channel_ = names.CaptureStatus(options_.camera_id);
  RIGRECON_CHECK(::pipe2(wake_pipe_, O_NONBLOCK | O_CLOEXEC) == 0) << std::strerror(errno);
  OpenJsonOut(false);
  msg_.camera_id = options_.camera_id;
  last_status_monotonic_ = MonotonicUtime();
  GetLogger("capture")->info("camera {}: backend {} source {} -> {} (status on {}, bus '{}')", options_.camera_id,
                             source_->Backend(), source_->Description(), tags_channel_, status_channel_,
                             options_.lcm_url);
}

CaptureDaemon::~CaptureDaemon() {
  if (json_ != nullptr) std::fclose(json_);
  for (int fd : wake_pipe_) {
    if (fd >= 0) ::close(fd);
  }
}

void CaptureDaemon::OpenJsonOut(bool append) {
  if (options_.json_out.empty()) return;
  if (options_.json_out == "-") {
    if (json_ != nullptr) return;
    // The JSON lines own stdout: keep a private copy of fd 1 for them and point fd 1 at stderr, so that
    // libraries printing to stdout (libapriltag's JPEG decoder warns with printf) cannot corrupt the stream.
    std::fflush(stdout);
    const int fd = ::dup(STDOUT_FILENO);
    if (fd < 0 || (json_ = ::fdopen(fd, "w")) == nullptr) throw InputError("--json-out -: cannot dup stdout");
    ::dup2(STDERR_FILENO, STDOUT_FILENO);
    json_is_stdout_ = true;
    return;
  }
  if (json_ != nullptr) std::fclose(json_);
  json_ = std::fopen(options_.json_out.c_str(), append ? "a" : "w");
  if (json_ == nullptr) {
    const std::string message = "cannot open --json-out " + options_.json_out + ": " + std::strerror(errno);
    if (!append) throw InputError(message);
    RecordError(message);
  }
}

void CaptureDaemon::RequestStop() {
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_pipe_[1], &byte, 1);
}

void CaptureDaemon::RecordError(const std::string& error) {
  ++errors_;
  last_error_ = error;
  last_error_utime_ = NowUtime();
  GetLogger("capture")->warn("camera {}: {}", options_.camera_id, error);
}

void CaptureDaemon::Reload() {
  auto log = GetLogger("capture");
  log->info("camera {}: SIGHUP: reopening outputs{}", options_.camera_id, reload_ ? ", reloading detector" : "");
  if (json_ != nullptr && !json_is_stdout_) OpenJsonOut(true);
  if (!reload_) return;
  try {
    DetectorOptions detector = reload_();
    detector_ = std::make_unique<TagDetector>(detector);
    options_.detector = detector;
  } catch (const std::exception& e) {
    RecordError(std::string("reload failed, keeping the old detector: ") + e.what());
  }
}

void CaptureDaemon::WriteJson(const rigrecon::tag_frame_t& msg) {
  if (json_ == nullptr) return;
  nlohmann::json line;
  line["camera"] = msg.camera_id;
  line["seq"] = msg.seq;
  line["utime"] = msg.utime;
  line["source"] = msg.source;
  nlohmann::json detections = nlohmann::json::array();
  for (const auto& d : msg.detections) {
    nlohmann::json corners = nlohmann::json::array();
    for (const auto& c : d.corners) corners.push_back({c[0], c[1]});
    detections.push_back({{"id", d.id},
                          {"hamming", d.hamming},
                          {"margin", d.decision_margin},
                          {"center", {d.center[0], d.center[1]}},
                          {"corners", corners}});
  }
  line["detections"] = std::move(detections);
  const std::string text = io::DumpJson(line) + "\n";
  if (std::fwrite(text.data(), 1, text.size(), json_) != text.size() || std::fflush(json_) != 0) {
    RecordError("cannot write --json-out " + options_.json_out + ": " + std::strerror(errno));
  }
}

void CaptureDaemon::ProcessFrame(const Frame& frame) {
  if (const std::string why = detector_->options().CheckImageSize(frame.gray.cols, frame.gray.rows); !why.empty()) {
    // Lost like an unreadable file: seq advances so the loss is a gap, the reason is counted.
    ++seq_;
    ++dropped_;
    last_read_failed_ = true;
    RecordError(frame.source + ": " + why);
    return;
  }
  const int64_t t0 = MonotonicUtime();
  std::vector<TagDetection> detections = detector_->Detect(frame.gray);
  const int64_t detect_us = MonotonicUtime() - t0;

  msg_.utime = frame.utime;
  msg_.seq = seq_;
  msg_.width = frame.gray.cols;
  msg_.height = frame.gray.rows;
  msg_.capture_utime = frame.capture_utime;
  msg_.detect_time_us = static_cast<int32_t>(std::min<int64_t>(detect_us, INT32_MAX));
  msg_.source = frame.source;
  msg_.num_detections = static_cast<int32_t>(detections.size());
  msg_.detections.resize(detections.size());
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const TagDetection& d = detections[i];
    rigrecon::tag_detection_t& out = msg_.detections[i];
    out.utime = frame.utime;
    out.seq = seq_;
    out.id = d.id;
    out.hamming = d.hamming;
    out.decision_margin = d.decision_margin;
    out.center[0] = d.center[0];
    out.center[1] = d.center[1];
    for (int k = 0; k < 4; ++k) {
      out.corners[k][0] = d.corners[static_cast<std::size_t>(k)][0];
      out.corners[k][1] = d.corners[static_cast<std::size_t>(k)][1];
    }
  }
  ++seq_;
  ++frames_;
  width_ = msg_.width;
  height_ = msg_.height;
  if (bus_->Publish(tags_channel_, msg_)) {
    ++published_;
  } else {
    RecordError("LCM publish on " + tags_channel_ + " failed");
  }
  detect_ms_.Add(static_cast<double>(detect_us) * 1e-3);
  latency_ms_.Add(static_cast<double>(NowUtime() - frame.capture_utime) * 1e-3);
  WriteJson(msg_);
}

std::string CaptureDaemon::CurrentState() const {
  if (ended_) return "finished";
  const std::string source_state = source_->State();
  if (source_state == "reopening") return "reopening";
  if (frames_ == 0) return last_read_failed_ ? "error" : "starting";
  return last_read_failed_ ? "error" : "running";
}

void CaptureDaemon::PublishStatus() {
  const int64_t now_mono = MonotonicUtime();
  rigrecon::capture_status_t s;
  s.utime = NowUtime();
  s.seq = status_seq_++;
  s.camera_id = options_.camera_id;
  s.backend = source_->Backend();
  s.source = source_->Description();
  s.state = CurrentState();
  const double elapsed_s = static_cast<double>(now_mono - last_status_monotonic_) * 1e-6;
  s.fps = elapsed_s > 0 ? static_cast<float>(static_cast<double>(frames_ - frames_at_last_status_) / elapsed_s)
                        : 0.0f;
  frames_at_last_status_ = frames_;
  last_status_monotonic_ = now_mono;
  s.frames = frames_;
  s.published = published_;
  s.dropped = dropped_;
  s.errors = errors_;
  s.reopens = source_->Reopens();
  s.detect_ms_p50 = static_cast<float>(detect_ms_.Percentile(50));
  s.detect_ms_p90 = static_cast<float>(detect_ms_.Percentile(90));
  s.detect_ms_p99 = static_cast<float>(detect_ms_.Percentile(99));
  s.latency_ms_p50 = static_cast<float>(latency_ms_.Percentile(50));
  s.latency_ms_p99 = static_cast<float>(latency_ms_.Percentile(99));
  s.width = width_;
  s.height = height_;
  s.last_error = last_error_;
  s.last_error_utime = last_error_utime_;
  if (!bus_->Publish(status_channel_, s)) {
    ++errors_;  // not RecordError: a failing bus would log at 1 Hz
  }
}

bool CaptureDaemon::Step() {
  if (ended_) return false;
  ReadResult r = source_->Read(&frame_);
  if (r.dropped > 0) {
    dropped_ += r.dropped;
    seq_ += r.dropped;
  }
  switch (r.status) {
    case ReadStatus::kFrame:
      last_read_failed_ = false;
      ProcessFrame(frame_);
      break;
    case ReadStatus::kNotReady:
      if (!r.error.empty()) RecordError(r.error);
      break;
    case ReadStatus::kBadFrame:
      // The slot counts: seq advances so the loss is visible as a gap.
      ++seq_;
      ++dropped_;
      last_read_failed_ = true;
      RecordError(r.error);
      break;
    case ReadStatus::kDeviceLost:
      RecordError(r.error);
      PublishStatus();  // say "reopening" now, not at the next period
      break;
    case ReadStatus::kEnd:
      if (!r.error.empty()) RecordError(r.error);
      ended_ = true;
      GetLogger("capture")->info("camera {}: end of {} after {} frames ({} dropped)", options_.camera_id,
                                 source_->Description(), frames_, dropped_);
      return false;
  }
  return true;
}

void CaptureDaemon::DrainBus() {
  bus_->Drain();
}

int CaptureDaemon::Run(int signal_fd) {
  auto log = GetLogger("capture");
  const int64_t status_period_us = static_cast<int64_t>(options_.status_period_s * 1e6);
  int64_t next_status = MonotonicUtime();  // first status at once ("starting")
  const int lcm_fd = bus_->Fileno();
  bool stop = false;
  while (!stop) {
    const int64_t now = MonotonicUtime();
    if (now >= next_status) {
      PublishStatus();
      next_status = now + status_period_us;
    }
    if (ended_ && options_.once) break;

    pollfd fds[4];
    int n = 0;
    const int wake_index = n;
    fds[n++] = {wake_pipe_[0], POLLIN, 0};
    int signal_index = -1;
    if (signal_fd >= 0) {
      signal_index = n;
      fds[n++] = {signal_fd, POLLIN, 0};
    }
    int lcm_index = -1;
    if (lcm_fd >= 0) {
      lcm_index = n;
      fds[n++] = {lcm_fd, POLLIN, 0};
    }
    int source_index = -1;
    const int source_fd = ended_ ? -1 : source_->PollFd();
    if (source_fd >= 0) {
      source_index = n;
      fds[n++] = {source_fd, POLLIN, 0};
    }
    int64_t wake_at = next_status;
    if (!ended_) wake_at = std::min(wake_at, source_->NextReadMonotonic());
    const int64_t wait_us = std::max<int64_t>(0, wake_at - now);
    const int timeout_ms = static_cast<int>(std::min<int64_t>((wait_us + 999) / 1000, 1000));
    const int rc = ::poll(fds, static_cast<nfds_t>(n), timeout_ms);
    if (rc < 0) {
      if (errno == EINTR) continue;
      log->error("camera {}: poll: {}", options_.camera_id, std::strerror(errno));
      continue;
    }
    if (fds[wake_index].revents & POLLIN) {
      stop = true;
      break;
    }
    if (signal_index >= 0 && (fds[signal_index].revents & POLLIN)) {
      for (int signo; (signo = SignalPipe::ReadPending(signal_fd)) != 0;) {
        if (signo == SIGHUP) {
          Reload();
        } else {
          log->info("camera {}: signal {} ({}): stopping", options_.camera_id, signo, strsignal(signo));
          stop = true;
        }
      }
      if (stop) break;
    }
    if (lcm_index >= 0 && (fds[lcm_index].revents & POLLIN)) DrainBus();
    const bool fd_ready = source_index >= 0 && fds[source_index].revents != 0;
    const bool due = !ended_ && source_->NextReadMonotonic() <= MonotonicUtime();
    if (fd_ready || due) Step();
  }
  ended_ = ended_ || stop;
  PublishStatus();  // last word: "finished" with the final counters
  DrainBus();
  log->info("camera {}: exiting: {} frames, {} published, {} dropped, {} errors", options_.camera_id, frames_,
            published_, dropped_, errors_);
  return 0;
}

DaemonStats CaptureDaemon::Stats() const {
  DaemonStats s;
  s.frames = frames_;
  s.published = published_;
  s.dropped = dropped_;
  s.errors = errors_;
  s.reopens = source_->Reopens();
  s.next_seq = seq_;
  s.status_published = status_seq_;
  s.state = CurrentState();
  s.last_error = last_error_;
  return s;
}

}  // namespace rigrecon::capture
