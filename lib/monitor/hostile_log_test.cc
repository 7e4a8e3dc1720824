// Issue 14 items 4, 5, 11: damaged lcm-logs. liblcm's reader segfaulted on datalen = INT32_MAX and stopped
// silently at the first damaged header; a non-UTF-8 channel name made the JSON writer throw. The one bounded
// reader (bus/log_reader.h) skips to the next valid event, counts what it skipped, and the summary says so.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "bus/log_reader.h"
#include "bus/testing/sample_messages.h"
#include "common/check.h"
#include "monitor/log_summary.h"

namespace rigrecon::monitor {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rigrecon_hostile_" + name + ".lcm")).string();
}

// Ten tag frames of cam0 (seq 0..9), one per event; returns the byte offset of each event.
std::vector<int64_t> WriteLog(const std::string& path, const std::string& channel = "TAGS_cam0") {
  std::vector<int64_t> offsets;
  lcm::LogFile log(path, "w");
  for (int64_t seq = 0; seq < 10; ++seq) {
    offsets.push_back(static_cast<int64_t>(std::filesystem::exists(path) ? std::filesystem::file_size(path) : 0));
    tag_frame_t f = bus::testing::MakeFrame("cam0", 1'700'000'000'000'000 + seq * 33'333, 2);
    f.seq = seq;
    std::vector<uint8_t> buf(static_cast<std::size_t>(f.getEncodedSize()));
    f.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent ev{0, 1 + seq, channel, static_cast<int32_t>(buf.size()), buf.data()};
    EXPECT_EQ(log.writeEvent(&ev), 0);
    std::fflush(log.getFilePtr());
  }
  return offsets;
}

std::vector<uint8_t> ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteAll(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void PutBe32(std::vector<uint8_t>* bytes, std::size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) (*bytes)[at + static_cast<std::size_t>(k)] = static_cast<uint8_t>(v >> (24 - 8 * k));
}

TEST(HostileLog, DatalenInt32MaxIsSkippedNotFollowed) {
  const std::string path = TempPath("datalen");
  const auto offsets = WriteLog(path);
  std::vector<uint8_t> bytes = ReadAll(path);
  PutBe32(&bytes, static_cast<std::size_t>(offsets[3]) + 24, 0x7fffffff);  // event 3's datalen
  WriteAll(path, bytes);

  bus::LogReader reader(path);
  bus::LogEvent e;
  std::vector<int64_t> times;
  while (reader.Next(&e)) times.push_back(e.timestamp);
  EXPECT_EQ(times, (std::vector<int64_t>{1, 2, 3, 5, 6, 7, 8, 9, 10}));
  EXPECT_TRUE(reader.stats().Lost());
  EXPECT_EQ(reader.stats().corrupt_regions, 1);
  EXPECT_EQ(reader.stats().skipped_bytes, offsets[4] - offsets[3]);
  EXPECT_NE(reader.stats().Describe().find("1 corrupt region"), std::string::npos);

  const LogSummary s = SummarizeLog(path, {});
  EXPECT_EQ(s.events, 9);
  EXPECT_EQ(s.cameras.at("cam0").frames, 9);
  EXPECT_EQ(s.cameras.at("cam0").seq_gaps, 1);
  EXPECT_TRUE(s.log.Lost());
  EXPECT_NE(LogSummaryToJson(s).find("\"corrupt_regions\": 1"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(HostileLog, ReplayGoesOnAfterADamagedHeaderAndCountsIt) {
  // Damage in the middle (a smashed header and a datalen that still fits in the file but swallows the events
  // behind it) used to end the replay there, half the log unread, exit 0.
  const std::string path = TempPath("middle");
  const auto offsets = WriteLog(path);
  std::vector<uint8_t> bytes = ReadAll(path);
  for (std::size_t k = 0; k < 10; ++k) bytes[static_cast<std::size_t>(offsets[2]) + k] ^= 0x5a;
  PutBe32(&bytes, static_cast<std::size_t>(offsets[6]) + 24,
          static_cast<uint32_t>(offsets[8] - offsets[6]));  // event 6 claims to run into event 8
  WriteAll(path, bytes);
  bus::LogReadStats stats;
  const auto events = bus::ReadLogBuffer(bytes.data(), bytes.size(), &stats);
  std::vector<int64_t> times;
  for (const auto& e : events) times.push_back(e.timestamp);
  EXPECT_EQ(times, (std::vector<int64_t>{1, 2, 4, 5, 6, 8, 9, 10}));
  EXPECT_EQ(stats.corrupt_regions, 2);
  EXPECT_FALSE(stats.truncated_tail);
  std::filesystem::remove(path);
}

TEST(HostileLog, TruncatedLastEventAndGarbageAreReported) {
  const std::string path = TempPath("tail");
  const auto offsets = WriteLog(path);
  std::vector<uint8_t> bytes = ReadAll(path);
  ASSERT_GT(bytes.size(), 7u);
  bytes.erase(bytes.end() - 7, bytes.end());  // (not resize: GCC 12 under ASan warns of a huge memset bound)
  bus::LogReadStats stats;
  EXPECT_EQ(bus::ReadLogBuffer(bytes.data(), bytes.size(), &stats).size(), 9u);
  EXPECT_TRUE(stats.truncated_tail);
  EXPECT_TRUE(stats.Lost());
  const std::vector<uint8_t> garbage(1000, 0xed);
  EXPECT_TRUE(bus::ReadLogBuffer(garbage.data(), garbage.size(), &stats).empty());
  EXPECT_EQ(stats.skipped_bytes, 1000);
  EXPECT_TRUE(stats.Lost());
  bytes = ReadAll(path);
  EXPECT_EQ(bus::ReadLogBuffer(bytes.data(), bytes.size(), &stats).size(), 10u);
  EXPECT_FALSE(stats.Lost());
  EXPECT_EQ(stats.Describe(), "");
  EXPECT_THROW(bus::LogReader("/nonexistent.lcm"), InputError);
  EXPECT_THROW(bus::LogReader(std::filesystem::temp_directory_path().string()), InputError);
  std::filesystem::remove(path);
}

TEST(HostileLog, NonUtf8ChannelNameIsWrittenAsJson) {
  const std::string path = TempPath("utf8");
  WriteLog(path, std::string("TAGS_m_\xff\xfe"));
  const LogSummary s = SummarizeLog(path, {});
  EXPECT_EQ(s.events, 10);
  std::string json;
  ASSERT_NO_THROW(json = LogSummaryToJson(s));
  EXPECT_NE(json.find("TAGS_m_\xef\xbf\xbd"), std::string::npos) << json;  // U+FFFD
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rigrecon::monitor
