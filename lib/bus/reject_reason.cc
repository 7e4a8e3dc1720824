#include "bus/reject_reason.h"

#include "common/check.h"

namespace rigrecon::bus {

const char* RejectReasonName(RejectReason reason) {
  switch (reason) {
    case RejectReason::kNone: return "none";
    case RejectReason::kTooLarge: return "too_large";
    case RejectReason::kTruncated: return "truncated";
    case RejectReason::kWrongType: return "wrong_type";
    case RejectReason::kNegativeLength: return "negative_length";
    case RejectReason::kLengthOverCap: return "length_over_cap";
    case RejectReason::kLengthOverBuffer: return "length_over_buffer";
    case RejectReason::kBadString: return "bad_string";
    case RejectReason::kTrailingBytes: return "trailing_bytes";
    case RejectReason::kDecodeFailed: return "decode_failed";
    case RejectReason::kNonFinite: return "non_finite";
    case RejectReason::kUnknownCamera: return "unknown_camera";
    case RejectReason::kChannelMismatch: return "channel_mismatch";
    case RejectReason::kBadImageSize: return "bad_image_size";
    case RejectReason::kOutOfImage: return "out_of_image";
    case RejectReason::kTooManyItems: return "too_many_items";
    case RejectReason::kTimeBackwards: return "time_backwards";
    case RejectReason::kTimeFuture: return "time_future";
    case RejectReason::kBadValue: return "bad_value";
    case RejectReason::kDuplicateId: return "duplicate_id";
    case RejectReason::kTimeJump: return "time_jump";
    case RejectReason::kHandlerError: return "handler_error";
    case RejectReason::kCount: break;
  }
  return "unknown";
}

void RejectCounters::Count(RejectReason reason) {
  const int i = static_cast<int>(reason);
  RIGRECON_CHECK(i > 0 && i < kNumRejectReasons) << "reason " << i;
  counts_[i].fetch_add(1, std::memory_order_relaxed);
}

int64_t RejectCounters::Get(RejectReason reason) const {
  return counts_[static_cast<int>(reason)].load(std::memory_order_relaxed);
}

int64_t RejectCounters::TotalRejected() const {
  int64_t total = 0;
  for (int i = 1; i < kNumRejectReasons; ++i) total += counts_[i].load(std::memory_order_relaxed);
  return total;
}

std::vector<std::pair<std::string, int64_t>> RejectCounters::Snapshot(bool all) const {
  std::vector<std::pair<std::string, int64_t>> out;
  for (int i = 1; i < kNumRejectReasons; ++i) {
    const int64_t c = counts_[i].load(std::memory_order_relaxed);
    if (all || c != 0) out.emplace_back(RejectReasonName(static_cast<RejectReason>(i)), c);
  }
  return out;
}

}  // namespace rigrecon::bus
