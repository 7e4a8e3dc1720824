// The one reader of lcm-log files (replay, rigrecon-logstat, tests): bounded and resynchronising.
//
// lcm-log format (LCM's eventlog, big-endian): per event a 28-byte header
//   uint32 sync = 0xEDA1DA01, int64 eventnum, int64 timestamp (µs), int32 channellen, int32 datalen
// then the channel name (channellen bytes, no NUL) and the data (datalen bytes).
//
// liblcm's reader trusts the header: a datalen of INT32_MAX makes it malloc 2 GB, fail, and fread into NULL,
// and any damaged header ends the log early without a word. This reader checks every header before it
// allocates (channel 1..kMaxChannel bytes, data 0..max_data_bytes and within the file, no valid event inside
// its extent), and on a bad header scans forward to the next sync word whose header is plausible and followed
// by another event, counting what it skipped. A caller says "lost data" when stats().Lost().
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace rigrecon::bus {

struct LogEvent {
  int64_t eventnum = 0;
  int64_t timestamp = 0;  // µs
  std::string channel;
  std::vector<uint8_t> data;
  int64_t offset = 0;     // byte offset of the event's sync word in the file
};

struct LogReadStats {
  int64_t events = 0;           // events returned
  int64_t corrupt_regions = 0;  // places where a header was bad and the reader had to resynchronise
  int64_t skipped_bytes = 0;    // bytes passed over while resynchronising (including a truncated last event)
  bool truncated_tail = false;  // the file ends inside an event
  bool Lost() const { return corrupt_regions > 0 || truncated_tail; }
  // Not an lcm-log at all: bytes but not one valid event (a caller reports it as bad input, exit 2).
  bool NotALog() const { return events == 0 && Lost(); }
  std::string Describe() const;  // "" when nothing was lost, else one line for the user
};

struct LogReaderLimits {
  static constexpr int32_t kMaxChannel = 1024;  // LCM itself allows 63 bytes
  int32_t max_data_bytes = 64 << 20;            // larger than any rigrecon message by far
};

class LogReader {
 public:
  static constexpr uint32_t kSyncWord = 0xEDA1DA01u;
  static constexpr int kHeaderBytes = 28;

  // Throws InputError when the file cannot be opened or is not a regular file.
  explicit LogReader(const std::string& path, LogReaderLimits limits = {});
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  // Next valid event; false at the end of the file. Never throws for damaged content.
  bool Next(LogEvent* event);
  const LogReadStats& stats() const { return stats_; }

 private:
  friend std::vector<LogEvent> ReadLogBuffer(const uint8_t*, std::size_t, LogReadStats*, LogReaderLimits);
  LogReader(const uint8_t* data, std::size_t size, LogReaderLimits limits);  // not copied: outlives the reader
  bool ReadAt(int64_t offset, void* out, std::size_t n);
  enum class Header { kBad, kOk, kNoSyncAfter };
  // A plausible header at `offset` (sync word, sane lengths, event inside the file); kOk when the next event
  // (or the end of the file) follows right after it.
  Header HeaderAt(int64_t offset, LogEvent* event, int32_t* channellen, int32_t* datalen);
  // Offset of the first kOk header in [from, to), or -1.
  int64_t FindHeader(int64_t from, int64_t to);

  std::FILE* file_ = nullptr;
  const uint8_t* buffer_ = nullptr;
  int64_t size_ = 0;
  int64_t pos_ = 0;
  LogReaderLimits limits_;
  LogReadStats stats_;
};

// Same checks over bytes in memory (the fuzz harness, and tests): every valid event in order.
std::vector<LogEvent> ReadLogBuffer(const uint8_t* data, std::size_t size, LogReadStats* stats,
                                    LogReaderLimits limits = {});

}  // namespace rigrecon::bus
