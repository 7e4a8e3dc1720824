// Why an incoming message was rejected. Every rejection is counted by reason (RejectCounters) and shown in the
// services' status messages (reconstruct_status_t.reject_reasons / reject_counts).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rigrecon::bus {

enum class RejectReason : int {
  kNone = 0,
  // Structural (before decoding): docs/architecture.md §5.
  kTooLarge,          // datagram larger than DecodeLimits::max_message_bytes
  kTruncated,         // shorter than the 8-byte fingerprint
  kWrongType,         // fingerprint is not the subscribed type's
  kNegativeLength,    // a declared array length < 0
  kLengthOverCap,     // a declared array/string length above the configured cap
  kLengthOverBuffer,  // a declared length needs more bytes than the datagram has left
  kBadString,         // string length < 1 or not NUL-terminated
  kTrailingBytes,     // bytes left after the last field
  kDecodeFailed,      // lcm-gen's decoder refused it (should not happen after the walk)
  kNonFinite,         // NaN or Inf in a float/double field
  // Semantic (after decoding).
  kUnknownCamera,     // camera id not in the rig configuration
  kChannelMismatch,   // camera id differs from the channel's camera
  kBadImageSize,      // width/height not positive or above the cap
  kOutOfImage,        // a point outside the image (beyond the tolerance)
  kTooManyItems,      // more detections than the configured cap
  kTimeBackwards,     // utime before the previous accepted one by more than the tolerance
  kTimeFuture,        // utime too far ahead of the clock
  kBadValue,          // another field out of its valid range (e.g. negative seq)
  kDuplicateId,       // one tag id twice in one frame
  kTimeJump,          // utime far ahead of what the camera's recent frames and their receive times predict
  // Handling.
  kHandlerError,      // the subscriber's handler threw; the exception was caught and counted
  kCount
};

constexpr int kNumRejectReasons = static_cast<int>(RejectReason::kCount);

// snake_case name, e.g. "length_over_buffer" (stable: used in status messages and tests).
const char* RejectReasonName(RejectReason reason);

// Thread-safe counters, one per reason, plus accepted messages.
class RejectCounters {
 public:
  void Count(RejectReason reason);
  void CountAccepted() { accepted_.fetch_add(1, std::memory_order_relaxed); }
  int64_t Get(RejectReason reason) const;
  int64_t accepted() const { return accepted_.load(std::memory_order_relaxed); }
  int64_t TotalRejected() const;
  // Non-zero counters as (name, count), in enum order; `all` includes zeros.
  std::vector<std::pair<std::string, int64_t>> Snapshot(bool all = false) const;

 private:
  std::array<std::atomic<int64_t>, kNumRejectReasons> counts_{};
  std::atomic<int64_t> accepted_{0};
};

}  // namespace rigrecon::bus
