// Two-process bus check (run inside a private network namespace by netns_bus_test.sh):
//   bus_peer pub URL CHANNEL N       publishes N tag_frame_t (seq 0..N-1) at ~1 kHz
//   bus_peer sub URL CHANNEL N T     receives until N messages or T seconds; prints "received K in_order 0|1"
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "bus/bus.h"
#include "bus/testing/sample_messages.h"
#include "common/check.h"
#include "common/time.h"

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: bus_peer pub|sub URL CHANNEL N [TIMEOUT_S]\n");
    return 2;
  }
  const std::string mode = argv[1], url = argv[2], channel = argv[3];
  const int n = std::atoi(argv[4]);
  try {
    rigrecon::bus::Bus bus(url);
    if (mode == "pub") {
      for (int i = 0; i < n; ++i) {
        rigrecon::tag_frame_t f = rigrecon::bus::testing::MakeFrame("cam0", rigrecon::NowUtime(), 4);
        f.seq = i;
        if (!bus.Publish(channel, f)) return 1;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      return 0;
    }
    const double timeout_s = argc > 5 ? std::atof(argv[5]) : 10.0;
    int received = 0;
    int64_t last_seq = -1;
    bool in_order = true;
    bus.Subscribe<rigrecon::tag_frame_t>(channel, [&](const rigrecon::tag_frame_t& f, const rigrecon::bus::ReceiveInfo&) {
      if (f.seq != last_seq + 1) in_order = false;
      last_seq = f.seq;
      ++received;
    });
    std::printf("ready\n");
    std::fflush(stdout);
    const int64_t end = rigrecon::MonotonicUtime() + static_cast<int64_t>(timeout_s * 1e6);
    while (received < n && rigrecon::MonotonicUtime() < end) bus.HandleTimeout(100);
    std::printf("received %d in_order %d rejected %lld\n", received, in_order ? 1 : 0,
                static_cast<long long>(bus.counters().TotalRejected()));
    return received == n && in_order ? 0 : 1;
  } catch (const rigrecon::InputError& e) {
    std::fprintf(stderr, "bus_peer: %s\n", e.what());
    return 2;
  }
}
