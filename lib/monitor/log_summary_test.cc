#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "bus/testing/sample_messages.h"
#include "common/check.h"
#include "monitor/log_summary.h"

namespace rigrecon::monitor {
namespace {

template <class T>
void Write(lcm::LogFile& log, const std::string& channel, const T& msg, int64_t t) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  lcm::LogEvent ev{0, t, channel, static_cast<int32_t>(buf.size()), buf.data()};
  ASSERT_EQ(log.writeEvent(&ev), 0);
}

TEST(LogSummary, CountsFramesGapsRestartsAndStatus) {
  const std::string path = (std::filesystem::temp_directory_path() / "rigrecon_logstat_test.lcm").string();
  {
    lcm::LogFile log(path, "w");
    ASSERT_TRUE(log.good());
    int64_t t = 1;
    for (int64_t seq : {0, 1, 2, 4, 5, 0, 1}) {  // one gap (3), one restart
      tag_frame_t f = bus::testing::MakeFrame("cam0", 1'700'000'000'000'000 + seq, 2);
      f.seq = seq;
      Write(log, "TAGS_cam0", f, t++);
    }
    Write(log, "TAGS_cam1", bus::testing::MakeFrame("cam1"), t++);
    Write(log, "CAPTURE_STATUS_cam1", bus::testing::MakeCaptureStatus(), t++);
    Write(log, "RECONSTRUCT_STATUS", bus::testing::MakeReconstructStatus(), t++);
    Write(log, "PLANAR_MOTION", bus::testing::MakePlanarMotion(), t++);
    reconstruct_status_t degraded = bus::testing::MakeReconstructStatus();
    degraded.state = "degraded";
    degraded.utime += 1'000'000;
    Write(log, "RECONSTRUCT_STATUS", degraded, t++);
    planar_motion_t missing = bus::testing::MakePlanarMotion();
    missing.message = "ok; cameras without points in every keyframe: cam0,cam2; more";
    Write(log, "PLANAR_MOTION", missing, t++);
    Write(log, "REFPLANE", bus::testing::MakeRefPlane(), t++);
    const uint8_t garbage[5] = {1, 2, 3, 4, 5};
    lcm::LogEvent ev{0, t++, "TAGS_cam0", 5, const_cast<uint8_t*>(garbage)};
    log.writeEvent(&ev);
  }
  const LogSummary s = SummarizeLog(path, {});
  EXPECT_EQ(s.events, 15);
  EXPECT_EQ(s.rejected, 1);
  EXPECT_EQ(s.cameras.at("cam0").frames, 7);
  EXPECT_EQ(s.cameras.at("cam0").seq_gaps, 1);
  EXPECT_EQ(s.cameras.at("cam0").seq_restarts, 1);
  EXPECT_EQ(s.cameras.at("cam0").detections, 14);
  EXPECT_EQ(s.cameras.at("cam1").frames, 1);
  EXPECT_EQ(s.last_capture_status.at("cam1").dropped, 1);
  ASSERT_TRUE(s.last_reconstruct_status.has_value());
  EXPECT_EQ(s.planar_messages, 2);
  EXPECT_EQ(s.planar_ok, 2);
  ASSERT_EQ(s.status_timeline.size(), 2u);
  EXPECT_EQ(s.status_timeline[1].second, "degraded");
  EXPECT_EQ(s.status_timeline[1].first - s.status_timeline[0].first, 1'000'000);
  ASSERT_EQ(s.planar_timeline.size(), 2u);
  EXPECT_EQ(s.planar_timeline[0].missing_cameras, "");
  EXPECT_EQ(s.planar_timeline[1].missing_cameras, "cam0,cam2");
  EXPECT_NE(LogSummaryToJson(s).find("\"seq_gaps\": 1"), std::string::npos);
  EXPECT_EQ(s.refplane_messages, 1);
  ASSERT_TRUE(s.last_refplane.has_value());
  const std::string json = LogSummaryToJson(s);
  EXPECT_NE(json.find("\"last_refplane\""), std::string::npos);
  EXPECT_NE(json.find("\"units\": \"m\""), std::string::npos);
  EXPECT_NE(json.find("\"T_camera_world\""), std::string::npos);
  std::filesystem::remove(path);
  EXPECT_THROW(SummarizeLog("/nonexistent.lcm", {}), InputError);
}

}  // namespace
}  // namespace rigrecon::monitor
