#include "reconstruct/service.h"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "bus/bus.h"
#include "bus/log_reader.h"
#include "common/check.h"
#include "common/logging.h"
#include "common/percentiles.h"
#include "common/time.h"
#include "io/json_util.h"

namespace rigrecon::reconstruct {

std::string RigChannelsPattern(const config::RigConfig& rig) {
  return bus::RegexEscape(rig.lcm.channel_prefix) + "(TAGS_.*|CAPTURE_STATUS_.*|PLANAR_MOTION|REFPLANE|RECONSTRUCT_STATUS)" +
         bus::RegexEscape(rig.lcm.channel_suffix);
}

LogSink::LogSink(const std::string& path, bus::ChannelNames names, const int64_t* clock, ResultSink* next)
    : log_(std::make_unique<lcm::LogFile>(path, "w")), names_(std::move(names)), clock_(clock), next_(next) {
  if (!log_->good()) throw InputError("cannot open '" + path + "' for writing an lcm-log");
}

template <class T>
void LogSink::Write(const std::string& channel, const T& msg) {
  const int size = msg.getEncodedSize();
  buffer_.resize(static_cast<std::size_t>(std::max(size, 0)));
  if (size <= 0 || msg.encode(buffer_.data(), 0, size) != size) return;
  lcm::LogEvent e;
  e.eventnum = 0;
  e.timestamp = clock_ ? *clock_ : msg.utime;
  e.channel = channel;
  e.datalen = size;
  e.data = buffer_.data();
  if (log_->writeEvent(&e) == 0) ++events_;
}

void LogSink::OnPlanar(const planar_motion_t& m) {
  Write(names_.PlanarMotion(), m);
  if (next_) next_->OnPlanar(m);
}
void LogSink::OnRefplane(const refplane_t& m) {
  Write(names_.RefPlane(), m);
  if (next_) next_->OnRefplane(m);
}
void LogSink::OnStatus(const reconstruct_status_t& m) {
  Write(names_.ReconstructStatus(), m);
  if (next_) next_->OnStatus(m);
}

namespace {

class CountingSink : public ResultSink {
 public:
  explicit CountingSink(ReplaySummary* s) : s_(s) {}
  void OnPlanar(const planar_motion_t&) override { ++s_->planar; }
  void OnRefplane(const refplane_t&) override { ++s_->refplane; }
  void OnStatus(const reconstruct_status_t&) override { ++s_->status; }

 private:
  ReplaySummary* s_;
};

class BusSink : public ResultSink {
 public:
  BusSink(bus::Bus* bus, bus::ChannelNames names, ResultSink* next) : bus_(bus), names_(std::move(names)), next_(next) {}
  void OnPlanar(const planar_motion_t& m) override {
    bus_->Publish(names_.PlanarMotion(), m);
    if (next_) next_->OnPlanar(m);
  }
  void OnRefplane(const refplane_t& m) override {
    bus_->Publish(names_.RefPlane(), m);
    if (next_) next_->OnRefplane(m);
  }
  void OnStatus(const reconstruct_status_t& m) override {
    bus_->Publish(names_.ReconstructStatus(), m);
    if (next_) next_->OnStatus(m);
  }

 private:
  bus::Bus* bus_;
  bus::ChannelNames names_;
  ResultSink* next_;
};

}  // namespace

void ReplayEvents(const std::vector<Event>& events, bus::MessageRouter* router, Reconstructor* rec, int64_t* clock) {
  for (const Event& e : events) {
    *clock = e.timestamp;
    router->Dispatch(e.data.data(), e.data.size(), bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()});
    rec->Tick();
  }
  rec->Finish();
}

ReplaySummary RunReplay(const config::RigConfig& rig, const ReplayOptions& options, PlanarWindowSolver* planar,
                        RefplaneWindowSolver* refplane, ReconstructorOptions ropt) {
  ReplaySummary summary;
  bus::LogReader in(options.log_path);  // throws InputError; bounded, resynchronises over damage
  int64_t now = 0;
  const bus::ChannelNames names{rig.lcm.channel_prefix, rig.lcm.channel_suffix};
  CountingSink counting(&summary);
  std::unique_ptr<LogSink> log_sink;
  ResultSink* sink = &counting;
  if (!options.out_log.empty()) {
    log_sink = std::make_unique<LogSink>(options.out_log, names, &now, &counting);
    sink = log_sink.get();
  }
  ropt.deterministic = options.deterministic;
  bus::MessageRouter router;
  Reconstructor rec(rig, ropt, planar, refplane, sink, [&now] { return now; });
  rec.Attach(&router);
  bus::LogEvent e;
  while (in.Next(&e)) {
    ++summary.events;
    now = e.timestamp;
    if (router.Dispatch(e.data.data(), e.data.size(), bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()})) {
      ++summary.dispatched;
    }
    rec.Tick();
  }
  summary.log = in.stats();
  rec.Finish();
  const planar::PlanarResult est = rec.RigEstimate();
  summary.final_status = planar::StatusName(est.status);
  if (!options.out_json.empty()) io::WriteTextFile(options.out_json, PlanarResultJson(est, options.deterministic));
  return summary;
}

int RunLive(const config::RigConfig& rig, const LiveOptions& options, PlanarWindowSolver* planar, RefplaneWindowSolver* refplane) {
  auto log = GetLogger("reconstruct");
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGTERM);
  if (sigprocmask(SIG_BLOCK, &mask, nullptr) != 0) throw InputError(std::string("sigprocmask: ") + std::strerror(errno));
  const int sfd = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
  if (sfd < 0) throw InputError(std::string("signalfd: ") + std::strerror(errno));

  const std::string url = options.url.empty() ? rig.lcm.url : options.url;
  bus::Bus bus(url);
  const bus::ChannelNames names{rig.lcm.channel_prefix, rig.lcm.channel_suffix};
  int64_t now = 0;
  std::unique_ptr<LogSink> log_sink;
  if (!options.out_log.empty()) log_sink = std::make_unique<LogSink>(options.out_log, names, &now);
  BusSink sink(&bus, names, log_sink.get());
  ReconstructorOptions ropt;
  ropt.deterministic = false;
  ropt.async_solve = rig.reconstruct.live_async_solve;  // worker threads: ingest and the sync never wait for a solve
  Reconstructor rec(rig, ropt, planar, refplane, &sink, [] { return NowUtime(); });
  rec.Attach(&bus);
  log->info("listening on {} for {} ({} cameras), window {} step {}", url, names.TagsPattern(), rig.cameras.size(),
            rig.reconstruct.window, rig.reconstruct.step);
  bool stop = false;
  while (!stop) {
    pollfd fds[3] = {{bus.Fileno(), POLLIN, 0}, {sfd, POLLIN, 0}, {rec.completion_fd(), POLLIN, 0}};
    const int r = poll(fds, 3, 100);
    now = NowUtime();
    if (r < 0 && errno != EINTR) {
      log->error("poll: {}", std::strerror(errno));
      break;
    }
    // Small batches: the signal fd is looked at again after at most 20 messages (and at most one window).
    if (r > 0 && (fds[0].revents & POLLIN)) bus.Drain(20);
    if (r > 0 && (fds[1].revents & POLLIN)) {
      signalfd_siginfo info{};
      if (read(sfd, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
        log->info("signal {}: stopping", info.ssi_signo);
      }
      stop = true;
    }
    now = NowUtime();
    rec.Tick();
  }
  rec.Finish(/*solve_pending=*/false);
  close(sfd);
  const planar::PlanarResult est = rec.RigEstimate();
  const std::vector<double>& solve = rec.stats().solve_ms;
  const std::vector<double>& solve_cpu = rec.stats().solve_cpu_ms;
  log->info("stopped: {} synchronised frames, {} windows ({} OK, {} superseded before solving), {} reference-plane "
            "solves ({} skipped busy), final estimate {}; latency exposure->publish p50 {:.1f} ms p99 {:.1f} ms; "
            "window time p50 {:.1f} ms p99 {:.1f} ms, its CPU time on the loop and planar worker threads p50 {:.1f} ms "
            "p99 {:.1f} ms (the solver's helper threads not counted)",
            rec.stats().synced_frames, rec.stats().windows, rec.stats().windows_ok, rec.stats().windows_superseded,
            rec.stats().refplane_solves, rec.stats().refplane_skipped, planar::StatusName(est.status),
            rec.stats().latency_ms.Percentile(50), rec.stats().latency_ms.Percentile(99), NearestRankPercentile(solve, 50),
            NearestRankPercentile(solve, 99), NearestRankPercentile(solve_cpu, 50), NearestRankPercentile(solve_cpu, 99));
  if (!options.out_json.empty()) {
    io::WriteTextFile(options.out_json, PlanarResultJson(est, false));
    log->info("wrote {}", options.out_json);
  }
  return 0;
}

}  // namespace rigrecon::reconstruct
