// rigrecon-view --replay: lcm-logs played into a MessageRouter in-process, paced by the logs' event times
// (speed x; 0 = as fast as possible), optionally in a loop. The same validated path as the live bus. Several
// logs (e.g. the tags a rig recorded and the results a replay of them wrote) are merged by event time.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bus/router.h"

namespace rigrecon::view {

struct PlayOptions {
  double speed = 1.0;  // 0: no pacing
  bool loop = false;
};

// Returns the number of events dispatched. Stops early when *stop becomes true. `on_pass(n)` is called when
// pass n (1, 2, ...) starts. Throws InputError when a log cannot be opened or all are empty.
int64_t PlayLogs(const std::vector<std::string>& paths, bus::MessageRouter* router, const PlayOptions& options,
                 const std::atomic<bool>* stop, const std::function<void(int)>& on_pass = {});

// Throws InputError unless every log opens and holds at least one event (checked before serving).
void CheckLogs(const std::vector<std::string>& paths);

}  // namespace rigrecon::view
