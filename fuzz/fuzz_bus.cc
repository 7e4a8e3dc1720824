// libFuzzer harness: the bus's pre-decode walker (CheckWire), SafeDecode and, for tag_frame_t, the semantic
// validator, over every message type. The first input byte picks the type, the rest is the datagram.
// Invariants checked: nothing crashes, leaks or trips a sanitizer; an accepted datagram re-encodes to the
// same bytes (the walker and lcm-gen's decoder agree on what the datagram is).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "bus/router.h"
#include "bus/safe_decode.h"
#include "bus/tag_frame_validator.h"
#include "rigrecon/affine_camera_t.hpp"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/refplane_view_t.hpp"
#include "rigrecon/tag_detection_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace {

template <class T>
void Exercise(const uint8_t* data, std::size_t size) {
  rigrecon::bus::DecodeLimits limits;
  T msg;
  const rigrecon::bus::WireCheck check = rigrecon::bus::SafeDecode(data, size, limits, &msg);
  rigrecon::bus::DumpWire(rigrecon::bus::layout::LayoutOf<T>(), T::getHash(), data, size);
  if (!check.ok()) return;
  std::vector<uint8_t> again(static_cast<std::size_t>(msg.getEncodedSize()));
  if (msg.encode(again.data(), 0, static_cast<int>(again.size())) != static_cast<int>(size) ||
      !std::equal(again.begin(), again.end(), data)) {
    std::abort();  // accepted bytes that do not round-trip
  }
  if constexpr (std::is_same_v<T, rigrecon::tag_frame_t>) {
    int64_t now = 1'700'000'000'000'000;
    rigrecon::bus::TagFrameValidator validator({}, {}, [&now] { return now; });
    validator.Check(msg, {"TAGS_" + msg.camera_id, now, size});
    now += 33'333;
    validator.Check(msg, {"TAGS_" + msg.camera_id, now, size});
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const uint8_t* body = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 8) {
    case 0: Exercise<rigrecon::tag_frame_t>(body, n); break;
    case 1: Exercise<rigrecon::tag_detection_t>(body, n); break;
    case 2: Exercise<rigrecon::capture_status_t>(body, n); break;
    case 3: Exercise<rigrecon::planar_motion_t>(body, n); break;
    case 4: Exercise<rigrecon::refplane_t>(body, n); break;
    case 5: Exercise<rigrecon::refplane_view_t>(body, n); break;
    case 6: Exercise<rigrecon::reconstruct_status_t>(body, n); break;
    case 7: Exercise<rigrecon::affine_camera_t>(body, n); break;
  }
  return 0;
}
