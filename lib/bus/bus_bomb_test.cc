// The allocation bomb of docs/architecture.md §5 / NOTES.md: lcm-gen 1.3.1's decoder resizes vectors to the declared length
// before checking the buffer (measured: 4.5 GB peak RSS for a 26-byte datagram declaring 2e8 elements). Our
// decode path must reject such datagrams with the process's peak RSS growing by less than 10 MB.
// Not run under ASan (its shadow memory makes RSS meaningless): label nosan.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "bus/bus.h"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::bus {
namespace {

int64_t PeakRssKb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

struct Bytes {
  std::vector<uint8_t> b;
  void I32(int32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(static_cast<uint32_t>(v) >> (24 - 8 * i)));
  }
  void I64(int64_t v) {
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(static_cast<uint64_t>(v) >> (56 - 8 * i)));
  }
  void Str(const std::string& s) {
    I32(static_cast<int32_t>(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(0);
  }
};

TEST(AllocationBomb, DeclaredHugeCountsAreRejectedWithoutAllocating) {
  Bus bus("memq://");
  int delivered = 0;
  bus.Subscribe<tag_frame_t>("TAGS_.*", [&](const tag_frame_t&, const ReceiveInfo&) { ++delivered; });
  const int64_t rss_before = PeakRssKb();
  ASSERT_GT(rss_before, 0);

  // (a) The 26-byte datagram: fingerprint, utime, seq, then the length prefix of the first variable-size field
  // (camera_id) saying 2e8 and two bytes of it.
  Bytes a;
  a.I64(tag_frame_t::getHash());
  a.I64(1);
  a.I64(2);
  a.b.push_back(0x0B);
  a.b.push_back(0xEB);  // truncated length prefix...
  ASSERT_EQ(a.b.size(), 26u);
  Bytes a2 = a;
  a2.b.resize(24);
  a2.I32(200'000'000);  // ...and a complete one: a 28-byte datagram declaring a 2e8-byte string
  // (b) The smallest tag_frame_t whose detection count says 2e8 (every field before it minimal): 62 bytes.
  Bytes b;
  b.I64(tag_frame_t::getHash());
  b.I64(1);              // utime
  b.I64(0);              // seq
  b.Str("cam0");         // camera_id
  b.I32(640);            // width
  b.I32(480);            // height
  b.I64(1);              // capture_utime
  b.I32(0);              // detect_time_us
  b.Str("");             // source
  b.I32(200'000'000);    // num_detections
  for (int i = 0; i < 1000; ++i) {
    bus.PublishRaw("TAGS_cam0", a.b.data(), a.b.size());
    bus.PublishRaw("TAGS_cam0", a2.b.data(), a2.b.size());
    bus.PublishRaw("TAGS_cam0", b.b.data(), b.b.size());
    bus.Drain();
  }
  const int64_t rss_after = PeakRssKb();
  EXPECT_EQ(delivered, 0);
  EXPECT_EQ(bus.counters().TotalRejected(), 3000);
  EXPECT_EQ(bus.counters().Get(RejectReason::kLengthOverBuffer), 2000);  // a, a2: more than the datagram holds
  EXPECT_EQ(bus.counters().Get(RejectReason::kLengthOverCap), 1000);     // b: 2e8 > the array cap
  EXPECT_LT(rss_after - rss_before, 10 * 1024) << "peak RSS grew by " << (rss_after - rss_before) << " kB";
  std::printf("peak RSS before %lld kB, after %lld kB\n", static_cast<long long>(rss_before), static_cast<long long>(rss_after));
}

}  // namespace
}  // namespace rigrecon::bus
