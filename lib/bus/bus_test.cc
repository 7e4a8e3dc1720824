// Bus layer: memq round trips of every message type, and one message per rejection reason with the counter
// that records it.
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "bus/bus.h"
#include "common/check.h"
#include "bus/tag_frame_validator.h"
#include "bus/testing/sample_messages.h"
#include "rigrecon/affine_camera_t.hpp"
#include "rigrecon/capture_status_t.hpp"
#include "rigrecon/planar_motion_t.hpp"
#include "rigrecon/reconstruct_status_t.hpp"
#include "rigrecon/refplane_t.hpp"
#include "rigrecon/refplane_view_t.hpp"
#include "rigrecon/tag_detection_t.hpp"
#include "rigrecon/tag_frame_t.hpp"

namespace rigrecon::bus {
namespace {

using namespace testing;  // NOLINT: sample messages

template <class T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  EXPECT_EQ(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

// Publishes `msg` on memq and checks that the subscriber gets a message that re-encodes to the same bytes
// (field for field identical, since LCM's encoding is canonical).
template <class T>
void ExpectMemqRoundTrip(const T& msg) {
  Bus bus("memq://");
  int received = 0;
  std::vector<uint8_t> got;
  bus.Subscribe<T>("CHAN", [&](const T& m, const ReceiveInfo& info) {
    ++received;
    got = Encode(m);
    EXPECT_EQ(info.channel, "CHAN");
  });
  ASSERT_TRUE(bus.Publish("CHAN", msg));
  while (bus.HandleTimeout(0) > 0) {
  }
  ASSERT_EQ(received, 1);
  EXPECT_EQ(got, Encode(msg));
  EXPECT_EQ(bus.counters().TotalRejected(), 0);
  EXPECT_EQ(bus.counters().accepted(), 1);
}

TEST(BusRoundTrip, EveryMessageType) {
  ExpectMemqRoundTrip(MakeDetection(3, 10, 20));
  ExpectMemqRoundTrip(MakeFrame());
  ExpectMemqRoundTrip(MakeCaptureStatus());
  ExpectMemqRoundTrip(MakeAffineCamera("camX"));
  ExpectMemqRoundTrip(MakePlanarMotion());
  ExpectMemqRoundTrip(MakeView("camY"));
  ExpectMemqRoundTrip(MakeRefPlane());
  ExpectMemqRoundTrip(MakeReconstructStatus());
}

TEST(BusRoundTrip, EveryTypeHasALayoutMatchingItsEncoding) {
  // The generated layout table must accept exactly what lcm-gen encodes, for every type.
  DecodeLimits limits;
#define RIGRECON_CHECK_LAYOUT(T)                                                               \
  {                                                                                            \
    T msg{};                                                                                   \
    const auto bytes = Encode(msg);                                                            \
    EXPECT_TRUE(CheckWire(layout::LayoutOf<T>(), T::getHash(), bytes.data(), bytes.size(), limits).ok()) << #T; \
  }
  RIGRECON_FOR_EACH_LCM_TYPE(RIGRECON_CHECK_LAYOUT)
#undef RIGRECON_CHECK_LAYOUT
  const auto pm = Encode(MakePlanarMotion());
  EXPECT_TRUE(CheckWire(layout::LayoutOf<planar_motion_t>(), planar_motion_t::getHash(), pm.data(), pm.size(), limits).ok());
}

// Byte-level access to an encoded tag_frame_t, to forge malformed datagrams.
struct Forge {
  std::vector<uint8_t> bytes;
  // Offset of num_detections: hash 8, utime 8, seq 8, camera_id (4 + len + 1), width 4, height 4,
  // capture_utime 8, detect_time_us 4, source (4 + len + 1).
  static std::size_t NumDetectionsOffset(const tag_frame_t& f) {
    return 8 + 8 + 8 + (4 + f.camera_id.size() + 1) + 4 + 4 + 8 + 4 + (4 + f.source.size() + 1);
  }
  void PutInt32(std::size_t at, int32_t v) {
    const uint32_t u = static_cast<uint32_t>(v);
    for (int i = 0; i < 4; ++i) bytes[at + i] = static_cast<uint8_t>(u >> (24 - 8 * i));
  }
};

class RejectionTest : public ::testing::Test {
 protected:
  RejectionTest()
      : bus_("memq://", Limits()),
        validator_(TagLimits(), names_, [this] { return now_; }) {
    bus_.Subscribe<tag_frame_t>(names_.TagsPattern(), [this](const tag_frame_t& f, const ReceiveInfo&) {
      if (f.source == "throw") throw std::runtime_error("handler failure");
      ++delivered_;
    }, validator_.AsValidator());
  }
  static DecodeLimits Limits() {
    DecodeLimits l;
    l.max_message_bytes = 64 * 1024;
    l.max_array_elements = 1024;
    l.max_string_bytes = 256;
    return l;
  }
  static TagFrameLimits TagLimits() {
    TagFrameLimits t;
    t.cameras = {"cam0", "cam1"};
    t.max_detections = 16;
    t.future_tolerance_us = 5'000'000;
    return t;
  }
  void SendRaw(const std::string& channel, const std::vector<uint8_t>& b) {
    ASSERT_TRUE(bus_.PublishRaw(channel, b.data(), b.size()));
    while (bus_.HandleTimeout(0) > 0) {
    }
  }
  void Send(const tag_frame_t& f, const std::string& channel = "TAGS_cam0") { SendRaw(channel, Encode(f)); }
  // Sends and expects exactly one more rejection, with `reason`, and no delivery.
  void ExpectRejected(RejectReason reason, const std::function<void()>& send) {
    const int64_t before = bus_.counters().Get(reason);
    const int64_t total_before = bus_.counters().TotalRejected();
    const int delivered_before = delivered_;
    send();
    EXPECT_EQ(bus_.counters().Get(reason), before + 1) << RejectReasonName(reason);
    EXPECT_EQ(bus_.counters().TotalRejected(), total_before + 1) << RejectReasonName(reason);
    EXPECT_EQ(delivered_, delivered_before) << RejectReasonName(reason);
  }

  ChannelNames names_;
  int64_t now_ = 1'700'000'000'000'000 + 1'000'000;
  Bus bus_;
  TagFrameValidator validator_;
  int delivered_ = 0;
};

TEST_F(RejectionTest, ValidFrameIsDelivered) {
  Send(MakeFrame());
  EXPECT_EQ(delivered_, 1);
  EXPECT_EQ(bus_.counters().TotalRejected(), 0);
}

TEST_F(RejectionTest, StructuralReasons) {
  const tag_frame_t good = MakeFrame();
  const std::size_t at = Forge::NumDetectionsOffset(good);
  ExpectRejected(RejectReason::kTooLarge, [&] { SendRaw("TAGS_cam0", std::vector<uint8_t>(70 * 1024, 0)); });
  ExpectRejected(RejectReason::kTruncated, [&] { SendRaw("TAGS_cam0", {1, 2, 3}); });
  ExpectRejected(RejectReason::kWrongType, [&] { SendRaw("TAGS_cam0", Encode(MakeCaptureStatus())); });
  ExpectRejected(RejectReason::kNegativeLength, [&] {
    Forge f{Encode(good)};
    f.PutInt32(at, -1);
    SendRaw("TAGS_cam0", f.bytes);
  });
  ExpectRejected(RejectReason::kLengthOverCap, [&] {
    Forge f{Encode(good)};
    f.PutInt32(at, 200'000'000);
    SendRaw("TAGS_cam0", f.bytes);
  });
  ExpectRejected(RejectReason::kLengthOverBuffer, [&] {
    Forge f{Encode(good)};
    f.PutInt32(at, 1000);  // within the cap, but 3 detections' worth of bytes follow
    SendRaw("TAGS_cam0", f.bytes);
  });
  ExpectRejected(RejectReason::kBadString, [&] {
    Forge f{Encode(good)};
    f.PutInt32(24, 0);  // camera_id length 0: lcm-gen would call assign(len - 1)
    SendRaw("TAGS_cam0", f.bytes);
  });
  ExpectRejected(RejectReason::kBadString, [&] {
    Forge f{Encode(good)};
    f.bytes[24 + 4 + good.camera_id.size()] = 'x';  // the NUL of camera_id
    SendRaw("TAGS_cam0", f.bytes);
  });
  ExpectRejected(RejectReason::kLengthOverCap, [&] {
    tag_frame_t f = good;
    f.source = std::string(300, 's');
    Send(f);
  });
  ExpectRejected(RejectReason::kTrailingBytes, [&] {
    auto b = Encode(good);
    b.push_back(0);
    SendRaw("TAGS_cam0", b);
  });
  ExpectRejected(RejectReason::kNonFinite, [&] {
    tag_frame_t f = good;
    f.detections[1].corners[2][1] = std::numeric_limits<double>::quiet_NaN();
    Send(f);
  });
  ExpectRejected(RejectReason::kNonFinite, [&] {
    tag_frame_t f = good;
    f.detections[0].decision_margin = std::numeric_limits<float>::infinity();
    Send(f);
  });
  // kDecodeFailed is defensive: after the walk lcm-gen's decoder has nothing left to refuse, so no datagram
  // reaches it. Every truncation point of a valid message is caught by the walk instead:
  const auto bytes = Encode(good);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const int64_t rejected = bus_.counters().TotalRejected();
    SendRaw("TAGS_cam0", std::vector<uint8_t>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)));
    EXPECT_EQ(bus_.counters().TotalRejected(), rejected + 1) << "prefix of " << n << " bytes";
  }
  EXPECT_EQ(bus_.counters().Get(RejectReason::kDecodeFailed), 0);
  EXPECT_EQ(delivered_, 0);
}

TEST_F(RejectionTest, SemanticReasons) {
  ExpectRejected(RejectReason::kUnknownCamera, [&] { Send(MakeFrame("cam9"), "TAGS_cam9"); });
  ExpectRejected(RejectReason::kChannelMismatch, [&] { Send(MakeFrame("cam1"), "TAGS_cam0"); });
  ExpectRejected(RejectReason::kBadImageSize, [&] {
    tag_frame_t f = MakeFrame();
    f.width = 0;
    Send(f);
  });
  ExpectRejected(RejectReason::kOutOfImage, [&] {
    tag_frame_t f = MakeFrame();
    f.detections[2].corners[0][0] = 700;
    Send(f);
  });
  ExpectRejected(RejectReason::kOutOfImage, [&] {
    tag_frame_t f = MakeFrame();
    f.detections[0].center[1] = -5;
    Send(f);
  });
  ExpectRejected(RejectReason::kTooManyItems, [&] { Send(MakeFrame("cam0", 1'700'000'000'000'000, 17)); });
  ExpectRejected(RejectReason::kBadValue, [&] {
    tag_frame_t f = MakeFrame();
    f.seq = -3;
    Send(f);
  });
  ExpectRejected(RejectReason::kTimeFuture, [&] { Send(MakeFrame("cam0", now_ + 6'000'000)); });
  Send(MakeFrame("cam0", now_ - 100));
  EXPECT_EQ(delivered_, 1);
  ExpectRejected(RejectReason::kTimeBackwards, [&] { Send(MakeFrame("cam0", now_ - 200)); });
  Send(MakeFrame("cam1", now_ - 200), "TAGS_cam1");  // per camera: cam1 has no history yet
  EXPECT_EQ(delivered_, 2);
  ExpectRejected(RejectReason::kHandlerError, [&] {
    tag_frame_t f = MakeFrame("cam1", now_);
    f.source = "throw";
    Send(f, "TAGS_cam1");
  });
  // Listing for the status message.
  const auto snap = bus_.counters().Snapshot();
  EXPECT_FALSE(snap.empty());
  for (const auto& [name, count] : snap) EXPECT_GT(count, 0) << name;
}

TEST(Channels, NamesAndPatterns) {
  ChannelNames n{"rigA.", "_x"};
  EXPECT_EQ(n.Tags("cam0"), "rigA.TAGS_cam0_x");
  EXPECT_EQ(n.PlanarMotion(), "rigA.PLANAR_MOTION_x");
  EXPECT_EQ(n.CameraOfTagsChannel("rigA.TAGS_cam0_x").value(), "cam0");
  EXPECT_FALSE(n.CameraOfTagsChannel("rigB.TAGS_cam0_x").has_value());
  EXPECT_TRUE(std::regex_match("rigA.TAGS_cam0_x", std::regex(n.TagsPattern())));
  EXPECT_FALSE(std::regex_match("rigAxTAGS_cam0_x", std::regex(n.TagsPattern())));
}

TEST(Bus, BadUrlThrowsInputError) { EXPECT_THROW(Bus("nosuchprovider://"), rigrecon::InputError); }

TEST(Bus, SubscribersOnOtherChannelsSeeNothing) {
  Bus bus("memq://");
  int a = 0, b = 0;
  bus.Subscribe<tag_frame_t>("TAGS_cam0", [&](const tag_frame_t&, const ReceiveInfo&) { ++a; });
  bus.Subscribe<tag_frame_t>("TAGS_cam1", [&](const tag_frame_t&, const ReceiveInfo&) { ++b; });
  bus.Publish("TAGS_cam0", MakeFrame());
  bus.Drain();
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 0);
}

TEST(Router, DispatchWithoutLcmUsesTheSameChecks) {
  MessageRouter router;
  int got = 0;
  router.Add<tag_frame_t>("TAGS_.*", [&](const tag_frame_t&, const ReceiveInfo&) { ++got; });
  const auto bytes = Encode(MakeFrame());
  EXPECT_TRUE(router.Dispatch(bytes.data(), bytes.size(), {"TAGS_cam0", 0, bytes.size()}));
  EXPECT_FALSE(router.Dispatch(bytes.data(), bytes.size() - 1, {"TAGS_cam0", 0, bytes.size() - 1}));
  EXPECT_FALSE(router.Dispatch(bytes.data(), bytes.size(), {"OTHER", 0, bytes.size()}));
  EXPECT_EQ(got, 1);
  EXPECT_EQ(router.counters().Get(RejectReason::kLengthOverBuffer) + router.counters().Get(RejectReason::kTruncated) +
                router.counters().Get(RejectReason::kBadString),
            1);
}

}  // namespace
}  // namespace rigrecon::bus
