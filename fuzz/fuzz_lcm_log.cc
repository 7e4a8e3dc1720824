// libFuzzer harness: the bounded lcm-log reader, and every event it returns through the validating router of
// a log summary (as rigrecon-logstat and --replay read logs).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "bus/log_reader.h"
#include "bus/router.h"
#include "bus/tag_frame_validator.h"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  rigrecon::bus::LogReadStats stats;
  rigrecon::bus::LogReaderLimits limits;
  limits.max_data_bytes = 1 << 20;
  const auto events = rigrecon::bus::ReadLogBuffer(data, size, &stats, limits);
  int64_t covered = stats.skipped_bytes;
  for (const auto& e : events) covered += 28 + static_cast<int64_t>(e.channel.size() + e.data.size());
  if (covered > static_cast<int64_t>(size)) std::abort();  // the reader invented bytes
  int64_t now = 0;
  rigrecon::bus::TagFrameValidator validator({}, {}, [&now] { return now; });
  rigrecon::bus::MessageRouter router;
  router.Add<rigrecon::tag_frame_t>("TAGS_.*", [](const rigrecon::tag_frame_t&, const rigrecon::bus::ReceiveInfo&) {},
                                    validator.AsValidator());
  router.Add<rigrecon::capture_status_t>("CAPTURE_STATUS_.*",
                                         [](const rigrecon::capture_status_t&, const rigrecon::bus::ReceiveInfo&) {});
  for (const auto& e : events) {
    now = e.timestamp;
    router.Dispatch(e.data.data(), e.data.size(), {e.channel, e.timestamp, e.data.size()});
  }
  return 0;
}
