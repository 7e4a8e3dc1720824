// Validation before decode (docs/architecture.md §5). lcm-gen 1.3.1's C++ `_decodeNoHash` resizes every vector to the
// declared length before it checks the buffer: a 26-byte datagram declaring 2e8 elements allocates gigabytes,
// and a string declaring length 0 makes std::string::assign(len - 1) throw. SafeDecode therefore walks the
// datagram with the type's generated layout table (lcm_layout.h) and checks every declared length against
// the bytes that remain and the caps below before lcm-gen's decoder runs. Works for every message type.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "bus/lcm_layout.h"
#include "bus/reject_reason.h"
#include "rigrecon_lcm_layouts.h"  // generated: LayoutOf<T> for every message type

namespace rigrecon::bus {

struct DecodeLimits {
  std::size_t max_message_bytes = 1 << 20;  // whole datagram
  int64_t max_array_elements = 4096;        // per array (product of its dimensions)
  int64_t max_string_bytes = 4096;          // per string, including the NUL
  int max_depth = 8;                        // nested struct depth
  bool reject_non_finite = true;            // NaN/Inf in any float or double field
};

struct WireCheck {
  RejectReason reason = RejectReason::kNone;
  std::string detail;  // field path and numbers, e.g. "detections: declared 200000000 > cap 4096"
  bool ok() const { return reason == RejectReason::kNone; }
};

// Walks `size` bytes at `data` (fingerprint first, then the fields of `type`). `hash` is the type's fingerprint
// (T::getHash()).
WireCheck CheckWire(const layout::Type& type, int64_t hash, const void* data, std::size_t size,
                    const DecodeLimits& limits);

// Every field of a valid datagram as sorted "path=value" lines (integers decimal, float/double as the hex of
// their IEEE bits, e.g. "detections[0].corners[1][0]=d4059000000000000"); "" if it does not walk. Used by the
// Java/Python interop check, whose dumpers print the same canonical form from their decoded objects.
std::string DumpWire(const layout::Type& type, int64_t hash, const void* data, std::size_t size);

// CheckWire, then T::decode. On failure `out` is untouched and the reason returned.
template <class T>
WireCheck SafeDecode(const void* data, std::size_t size, const DecodeLimits& limits, T* out) {
  WireCheck check = CheckWire(layout::LayoutOf<T>(), T::getHash(), data, size, limits);
  if (!check.ok()) return check;
  try {
    T msg;
    if (msg.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) {
      return {RejectReason::kDecodeFailed, "lcm-gen decode failed"};
    }
    *out = std::move(msg);
  } catch (const std::exception& e) {
    return {RejectReason::kDecodeFailed, std::string("lcm-gen decode threw: ") + e.what()};
  }
  return check;
}

}  // namespace rigrecon::bus
