#include "bus/log_reader.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/check.h"

namespace rigrecon::bus {
namespace {

uint32_t Be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
int64_t Be64(const uint8_t* p) {
  return static_cast<int64_t>((uint64_t{Be32(p)} << 32) | uint64_t{Be32(p + 4)});
}

}  // namespace

std::string LogReadStats::Describe() const {
  if (!Lost()) return "";
  std::string s = "damaged log: " + std::to_string(corrupt_regions) + " corrupt region(s), " +
                  std::to_string(skipped_bytes) + " bytes skipped";
  if (truncated_tail) s += ", the last event is truncated";
  return s + " (" + std::to_string(events) + " valid events read)";
}

LogReader::LogReader(const std::string& path, LogReaderLimits limits) : limits_(limits) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError("cannot read lcm-log '" + path + "': " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) throw InputError("lcm-log '" + path + "' is not a regular file");
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) throw InputError("cannot read lcm-log '" + path + "': " + std::strerror(errno));
  size_ = static_cast<int64_t>(st.st_size);
}

LogReader::LogReader(const uint8_t* data, std::size_t size, LogReaderLimits limits)
    : buffer_(data), size_(static_cast<int64_t>(size)), limits_(limits) {}

LogReader::~LogReader() {
  if (file_ != nullptr) std::fclose(file_);
}

bool LogReader::ReadAt(int64_t offset, void* out, std::size_t n) {
  if (offset < 0 || offset + static_cast<int64_t>(n) > size_) return false;
  if (buffer_ != nullptr) {
    if (n > 0) std::memcpy(out, buffer_ + offset, n);
    return true;
  }
  if (::fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0) return false;
  return std::fread(out, 1, n, file_) == n;
}

LogReader::Header LogReader::HeaderAt(int64_t offset, LogEvent* event, int32_t* channellen, int32_t* datalen) {
  uint8_t h[kHeaderBytes];
  if (!ReadAt(offset, h, sizeof h) || Be32(h) != kSyncWord) return Header::kBad;
  const auto cl = static_cast<int32_t>(Be32(h + 20));
  const auto dl = static_cast<int32_t>(Be32(h + 24));
  if (cl < 1 || cl > LogReaderLimits::kMaxChannel || dl < 0 || dl > limits_.max_data_bytes) return Header::kBad;
  const int64_t end = offset + kHeaderBytes + cl + dl;
  if (end > size_) return Header::kBad;
  event->eventnum = Be64(h + 4);
  event->timestamp = Be64(h + 12);
  *channellen = cl;
  *datalen = dl;
  if (end + 4 <= size_) {
    uint8_t next[4];
    if (!ReadAt(end, next, 4) || Be32(next) != kSyncWord) return Header::kNoSyncAfter;
  }
  return Header::kOk;
}

int64_t LogReader::FindHeader(int64_t from, int64_t to) {
  std::vector<uint8_t> chunk(64 * 1024);
  for (int64_t at = from; at < to;) {
    const std::size_t n = static_cast<std::size_t>(
        std::min({static_cast<int64_t>(chunk.size()), size_ - at, to - at + 3}));
    if (n < 4 || !ReadAt(at, chunk.data(), n)) break;
    for (std::size_t i = 0; i + 4 <= n && at + static_cast<int64_t>(i) < to; ++i) {
      if (chunk[i] == 0xED && Be32(&chunk[i]) == kSyncWord) {
        LogEvent probe;
        int32_t cl = 0, dl = 0;
        if (HeaderAt(at + static_cast<int64_t>(i), &probe, &cl, &dl) == Header::kOk) return at + static_cast<int64_t>(i);
      }
    }
    at += static_cast<int64_t>(n) - 3;
  }
  return -1;
}

bool LogReader::Next(LogEvent* event) {
  while (pos_ < size_) {
    int32_t cl = 0, dl = 0;
    Header header = HeaderAt(pos_, event, &cl, &dl);
    if (header == Header::kNoSyncAfter) {
      // Damage right after this event: either its datalen is wrong (then it swallows valid events, and a
      // valid header lies inside its claimed extent) or the next event is damaged (then this one is good).
      const int64_t end = pos_ + kHeaderBytes + cl + dl;
      header = FindHeader(pos_ + 1, end) >= 0 ? Header::kBad : Header::kOk;
    }
    if (header == Header::kOk) {
      event->channel.resize(static_cast<std::size_t>(cl));
      event->data.resize(static_cast<std::size_t>(dl));
      if (!ReadAt(pos_ + kHeaderBytes, event->channel.data(), event->channel.size()) ||
          !ReadAt(pos_ + kHeaderBytes + cl, event->data.data(), event->data.size())) {
        stats_.truncated_tail = true;  // the file shrank under us
        stats_.skipped_bytes += size_ - pos_;
        pos_ = size_;
        return false;
      }
      event->offset = pos_;
      pos_ += kHeaderBytes + cl + dl;
      ++stats_.events;
      return true;
    }
    // Damaged here: go on at the next plausible header. A sync word at pos_ whose event runs past the end of
    // the file, with nothing valid behind it, is a truncated last event (a logger killed mid-write).
    const int64_t start = pos_;
    uint8_t first[4];
    const bool starts_with_sync = ReadAt(start, first, 4) && Be32(first) == kSyncWord;
    const int64_t found = FindHeader(start + 1, size_);
    if (found < 0) {
      stats_.skipped_bytes += size_ - start;
      if (starts_with_sync) {
        stats_.truncated_tail = true;
      } else {
        ++stats_.corrupt_regions;
      }
      pos_ = size_;
      return false;
    }
    ++stats_.corrupt_regions;
    stats_.skipped_bytes += found - start;
    pos_ = found;
  }
  return false;
}

std::vector<LogEvent> ReadLogBuffer(const uint8_t* data, std::size_t size, LogReadStats* stats,
                                    LogReaderLimits limits) {
  LogReader reader(data, size, limits);
  std::vector<LogEvent> events;
  LogEvent e;
  while (reader.Next(&e)) events.push_back(e);
  if (stats != nullptr) *stats = reader.stats();
  return events;
}

}  // namespace rigrecon::bus
