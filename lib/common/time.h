// Time in rigrecon: int64 microseconds ("utime"). Message times are the system clock (CLOCK_REALTIME) so that
// several machines on a LAN agree to NTP/PTP accuracy; durations are measured on CLOCK_MONOTONIC.
#pragma once

#include <cstdint>

namespace rigrecon {

// µs since the Unix epoch, system clock.
int64_t NowUtime();
// µs on the monotonic clock (for durations and timeouts only; not comparable across machines).
int64_t MonotonicUtime();

}  // namespace rigrecon
