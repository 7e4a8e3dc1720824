#include "view/log_player.h"

#include <chrono>
#include <memory>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "common/check.h"

namespace rigrecon::view {

void CheckLogs(const std::vector<std::string>& paths) {
  for (const auto& p : paths) {
    lcm::LogFile log(p, "r");
    if (!log.good()) throw InputError("cannot read the lcm-log " + p);
    if (log.readNextEvent() == nullptr) throw InputError(p + " is not an lcm-log or holds no events");
  }
}

int64_t PlayLogs(const std::vector<std::string>& paths, bus::MessageRouter* router, const PlayOptions& options,
                 const std::atomic<bool>* stop, const std::function<void(int)>& on_pass) {
  if (!(options.speed >= 0)) throw InputError("--speed must be >= 0");
  if (paths.empty()) throw InputError("no log to replay");
  int64_t dispatched = 0;
  for (int pass = 1; pass == 1 || options.loop; ++pass) {
    std::vector<std::unique_ptr<lcm::LogFile>> logs;
    std::vector<const lcm::LogEvent*> head;
    for (const auto& p : paths) {
      logs.push_back(std::make_unique<lcm::LogFile>(p, "r"));
      if (!logs.back()->good()) throw InputError("cannot read the lcm-log " + p);
      head.push_back(logs.back()->readNextEvent());
    }
    if (on_pass) on_pass(pass);
    const auto wall0 = std::chrono::steady_clock::now();
    int64_t first = -1, events = 0;
    while (true) {
      std::size_t next = head.size();
      for (std::size_t i = 0; i < head.size(); ++i) {
        if (head[i] && (next == head.size() || head[i]->timestamp < head[next]->timestamp)) next = i;
      }
      if (next == head.size()) break;
      const lcm::LogEvent* e = head[next];
      if (stop && *stop) return dispatched;
      if (first < 0) first = e->timestamp;
      if (options.speed > 0) {
        const auto due = wall0 + std::chrono::microseconds(
                                     static_cast<int64_t>(static_cast<double>(e->timestamp - first) / options.speed));
        while (std::chrono::steady_clock::now() < due) {
          if (stop && *stop) return dispatched;
          std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
        }
      }
      router->Dispatch(e->data, static_cast<std::size_t>(e->datalen),
                       bus::ReceiveInfo{e->channel, e->timestamp, static_cast<std::size_t>(e->datalen)});
      ++dispatched;
      ++events;
      head[next] = logs[next]->readNextEvent();  // the previous event's memory belongs to the LogFile
    }
    if (events == 0) throw InputError("the logs to replay hold no events");
  }
  return dispatched;
}

}  // namespace rigrecon::view
