// Issue 14 items 4 and 11 end to end through RunReplay: a log whose event in the middle declares
// datalen = INT32_MAX (liblcm's reader segfaulted) or whose header is smashed (liblcm stopped there: "replayed
// 215 of 430 events, final estimate OK", exit 0) is replayed past the damage, and the summary says what was
// lost (services/reconstruct exits 1 then).
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "bus/log_reader.h"
#include "reconstruct/service.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::OracleSolver;
using testing::SceneOptions;
using testing::SyntheticRig;

TEST(ReplayDamage, ReplayGoesPastADamagedEventAndReportsTheLoss) {
  SceneOptions so;
  so.duration_s = 6;
  SyntheticRig rig(so);
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/damaged_in.lcm";
  const auto events = rig.Events();
  testing::WriteLog(path, events);
  // Offset of the middle event: 28-byte headers, channel and data of each event before it.
  const std::size_t middle = events.size() / 2;
  std::size_t offset = 0;
  for (std::size_t i = 0; i < middle; ++i) offset += 28 + events[i].channel.size() + events[i].data.size();
  for (bool smash : {false, true}) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset + (smash ? 0 : 24)));
    const char bytes[4] = {0x7f, static_cast<char>(0xff), static_cast<char>(0xff), static_cast<char>(0xff)};
    f.write(bytes, 4);  // datalen = INT32_MAX, or a smashed sync word
    f.close();
    OracleSolver oracle(&rig);
    ReplayOptions ro;
    ro.log_path = path;
    const ReplaySummary s = RunReplay(rig.Config(30, 10), ro, &oracle, nullptr);
    EXPECT_EQ(s.events, static_cast<int64_t>(events.size()) - 1) << smash;
    EXPECT_TRUE(s.log.Lost());
    EXPECT_EQ(s.log.corrupt_regions, 1);
    EXPECT_GT(s.planar, 10);
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rigrecon::reconstruct
