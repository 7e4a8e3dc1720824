// Running the Reconstructor: in-process replay of an lcm-log (deterministic, as fast as possible) and the live
// LCM service loop (one poll() over the LCM fd and a signal fd). services/reconstruct/main.cc only parses
// flags and calls these.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "bus/channels.h"
#include "bus/log_reader.h"
#include "config/rig_config.h"
#include "reconstruct/reconstructor.h"

namespace rigrecon::reconstruct {

// Regex (whole-name match, as LCM) of every channel of the rig: <prefix>(TAGS_.*|CAPTURE_STATUS_.*|
// PLANAR_MOTION|REFPLANE|RECONSTRUCT_STATUS)<suffix>, prefix and suffix escaped.
std::string RigChannelsPattern(const config::RigConfig& rig);

// Keeps every result in memory (tests, replay summaries).
class MemorySink : public ResultSink {
 public:
  void OnPlanar(const planar_motion_t& m) override { planar.push_back(m); }
  void OnRefplane(const refplane_t& m) override { refplane.push_back(m); }
  void OnStatus(const reconstruct_status_t& m) override { status.push_back(m); }
  std::vector<planar_motion_t> planar;
  std::vector<refplane_t> refplane;
  std::vector<reconstruct_status_t> status;
};

// Writes every result to an lcm-log (channels of `names`, event time = `*clock`), and forwards to `next`.
class LogSink : public ResultSink {
 public:
  LogSink(const std::string& path, bus::ChannelNames names, const int64_t* clock, ResultSink* next = nullptr);
  void OnPlanar(const planar_motion_t& m) override;
  void OnRefplane(const refplane_t& m) override;
  void OnStatus(const reconstruct_status_t& m) override;
  int64_t events() const { return events_; }

 private:
  template <class T>
  void Write(const std::string& channel, const T& msg);
  std::unique_ptr<lcm::LogFile> log_;
  bus::ChannelNames names_;
  const int64_t* clock_;
  ResultSink* next_;
  std::vector<uint8_t> buffer_;
  int64_t events_ = 0;
};

// The solvers the service uses (real_solvers.cc: lib/planar and lib/refplane behind the solvers.h seam).
struct SolverSet {
  std::unique_ptr<PlanarWindowSolver> planar;
  std::unique_ptr<RefplaneWindowSolver> refplane;  // null when the rig has no reference tag
};
SolverSet MakeSolvers(const config::RigConfig& rig);

struct ReplayOptions {
  std::string log_path;     // input lcm-log (ours or lcm-logger's)
  std::string out_log;      // optional: results as an lcm-log
  std::string out_json;     // optional: final rig estimate + trajectory, rigrecon.planar_result/1
  bool deterministic = true;  // wall-clock durations published as 0 (byte-identical output)
};

struct ReplaySummary {
  int64_t events = 0;        // log events read
  int64_t dispatched = 0;    // delivered to a subscription (accepted or rejected)
  int64_t planar = 0, refplane = 0, status = 0;
  std::string final_status;  // RigEstimate status name
  bus::LogReadStats log;     // damage the log reader skipped over (log.Lost(): the replay is incomplete)
};

// Reads the whole log in-process; time = each event's logged timestamp (never the wall clock). Throws
// InputError if the log cannot be read or an output cannot be written.
ReplaySummary RunReplay(const config::RigConfig& rig, const ReplayOptions& options, PlanarWindowSolver* planar,
                        RefplaneWindowSolver* refplane, ReconstructorOptions reconstructor_options = {});

// Replays already-read events through a reconstructor (tests). Event time drives the clock.
struct Event {
  int64_t timestamp = 0;
  std::string channel;
  std::vector<uint8_t> data;
};
void ReplayEvents(const std::vector<Event>& events, bus::MessageRouter* router, Reconstructor* rec, int64_t* clock);

struct LiveOptions {
  std::string url;        // LCM URL (from the rig config unless overridden)
  std::string out_json;   // optional: written at exit
  std::string out_log;    // optional: results also written to this log
};

// Runs until SIGINT/SIGTERM (blocked and read through a signalfd) or until `*stop` becomes true; returns the
// exit code. Throws InputError if LCM cannot start.
int RunLive(const config::RigConfig& rig, const LiveOptions& options, PlanarWindowSolver* planar, RefplaneWindowSolver* refplane);

}  // namespace rigrecon::reconstruct
