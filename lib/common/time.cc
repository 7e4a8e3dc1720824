#include "common/time.h"

#include <ctime>

namespace rigrecon {
namespace {
int64_t ClockUtime(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
}  // namespace

int64_t NowUtime() { return ClockUtime(CLOCK_REALTIME); }
int64_t MonotonicUtime() { return ClockUtime(CLOCK_MONOTONIC); }

}  // namespace rigrecon
