// Signals into the event loop (STYLE.md "Services"): sigaction handlers write the signal number as one byte
// into a non-blocking self-pipe whose read end the loop polls. Async-signal-safe; one pipe per process.
#pragma once

#include <initializer_list>

namespace rigrecon::capture {

class SignalPipe {
 public:
  // Installs handlers for `signals` (e.g. SIGINT, SIGTERM, SIGHUP) and returns the fd to poll. Idempotent.
  static int Install(std::initializer_list<int> signals);
  // Reads one pending signal number from `fd`, or 0 when none is pending.
  static int ReadPending(int fd);
};

}  // namespace rigrecon::capture
