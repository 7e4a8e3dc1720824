// Issue 14 items 8 and 9 at the validator: one forged future datagram must not displace a camera's clock,
// and a frame listing a tag twice is rejected.
#include <gtest/gtest.h>

#include <algorithm>

#include "bus/safe_decode.h"
#include "bus/tag_frame_validator.h"
#include "bus/testing/sample_messages.h"

namespace rigrecon::bus {
namespace {

constexpr int64_t kPeriod = 33'333;
constexpr int64_t kLatency = 20'000;  // receive time - exposure time of the real frames

class HostileFrameTest : public ::testing::Test {
 protected:
  // A real frame of cam1 exposed at `utime`, received kLatency later.
  RejectReason Real(int64_t utime) {
    now_ = utime + kLatency;
    return validator_.Check(testing::MakeFrame("cam1", utime, 3), {"TAGS_cam1", now_, 0});
  }
  // A datagram received at the current time claiming `utime`.
  RejectReason Forged(int64_t utime) {
    return validator_.Check(testing::MakeFrame("cam1", utime, 3), {"TAGS_cam1", now_, 0});
  }
  int64_t t0_ = 1'700'000'000'000'000;
  int64_t now_ = 0;
  TagFrameValidator validator_{{}, {}, [this] { return now_; }};
};

TEST_F(HostileFrameTest, OneFutureDatagramIsRejectedAndTheRealFramesGoOn) {
  for (int n = 0; n < 30; ++n) ASSERT_EQ(Real(t0_ + n * kPeriod), RejectReason::kNone) << n;
  EXPECT_EQ(Forged(now_ + 9'000'000), RejectReason::kTimeJump);  // within the 10 s future tolerance
  // The next 87 real frames (the attack blanked them as time_backwards) are all accepted.
  for (int n = 30; n < 117; ++n) EXPECT_EQ(Real(t0_ + n * kPeriod), RejectReason::kNone) << n;
  EXPECT_EQ(validator_.newest_utime(), t0_ + 116 * kPeriod);
}

TEST_F(HostileFrameTest, RepeatedSingleForgeriesBetweenRealFramesNeverTakeOver) {
  for (int n = 0; n < 200; ++n) {
    ASSERT_EQ(Real(t0_ + n * kPeriod), RejectReason::kNone) << n;
    if (n >= 15 && n % 2 == 0) {
      EXPECT_EQ(Forged(now_ + 9'000'000), RejectReason::kTimeJump) << n;
    }
  }
}

TEST_F(HostileFrameTest, AGenuineClockStepIsFollowedAfterAFewFrames) {
  for (int n = 0; n < 30; ++n) ASSERT_EQ(Real(t0_ + n * kPeriod), RejectReason::kNone);
  // The camera's clock jumps 3 s ahead (an NTP step): 4 frames rejected, then the new clock is followed.
  int rejected = 0;
  for (int n = 30; n < 40; ++n) {
    const int64_t exposure = t0_ + n * kPeriod;
    now_ = exposure + kLatency;
    if (validator_.Check(testing::MakeFrame("cam1", exposure + 3'000'000, 3), {"TAGS_cam1", now_, 0}) !=
        RejectReason::kNone) {
      ++rejected;
    }
  }
  EXPECT_EQ(rejected, 4);
}

TEST_F(HostileFrameTest, AForgedFirstFrameIsOvercomeByTheRealStream) {
  now_ = t0_;
  ASSERT_EQ(Forged(t0_ + 9'000'000), RejectReason::kNone);  // nothing to judge it against yet
  int rejected = 0;
  for (int n = 0; n < 20; ++n) rejected += Real(t0_ + n * kPeriod) != RejectReason::kNone;
  EXPECT_EQ(rejected, 4);  // time_backwards until 5 agreeing frames restart the camera's history
}

TEST_F(HostileFrameTest, DuplicateTagIdsAreRejected) {
  now_ = t0_ + kLatency;
  tag_frame_t f = testing::MakeFrame("cam1", t0_, 3);
  f.detections.push_back(f.detections[1]);
  f.detections.back().center[0] += 4;
  f.num_detections = 4;
  EXPECT_EQ(validator_.Check(f, {"TAGS_cam1", now_, 0}), RejectReason::kDuplicateId);
  EXPECT_STREQ(RejectReasonName(RejectReason::kDuplicateId), "duplicate_id");
  EXPECT_STREQ(RejectReasonName(RejectReason::kTimeJump), "time_jump");
  f.detections.pop_back();
  f.num_detections = 3;
  EXPECT_EQ(validator_.Check(f, {"TAGS_cam1", now_, 0}), RejectReason::kNone);
}

TEST(HostileWire, AStringWithANulInsideIsRejected) {
  // Found by fuzz/fuzz_bus (regression input fuzz/corpus/fuzz_bus/string_with_inner_nul_planar_motion): such
  // a string was accepted, decoded with the NUL inside, and re-encoded shorter.
  tag_frame_t f = testing::MakeFrame("cam1", 1'700'000'000'000'000, 1);
  f.source = "frameXname.png";
  std::vector<uint8_t> bytes(static_cast<std::size_t>(f.getEncodedSize()));
  f.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  tag_frame_t out;
  EXPECT_TRUE(SafeDecode(bytes.data(), bytes.size(), DecodeLimits{}, &out).ok());
  const auto x = std::find(bytes.begin(), bytes.end(), static_cast<uint8_t>('X'));
  ASSERT_NE(x, bytes.end());
  *x = 0;
  const WireCheck check = SafeDecode(bytes.data(), bytes.size(), DecodeLimits{}, &out);
  EXPECT_EQ(check.reason, RejectReason::kBadString) << check.detail;
  EXPECT_NE(check.detail.find("NUL inside"), std::string::npos) << check.detail;
}

}  // namespace
}  // namespace rigrecon::bus
