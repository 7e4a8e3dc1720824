// --shift-utime: several daemons replay one recording in step on the system clock, and a restarted daemon
// resumes at the recording's current position instead of starting over.
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/file_sources.h"
#include "common/time.h"

namespace rigrecon::capture {
namespace {

namespace fs = std::filesystem;

TEST(ShiftUtime, PacesOnTheSystemClockAndSkipsThePast) {
  const fs::path dir = fs::temp_directory_path() / "rigrecon_shift_utime_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream ts(dir / "timestamps.txt");
  for (int i = 0; i < 8; ++i) {
    cv::imwrite((dir / ("frame_" + std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_8U, cv::Scalar(i * 10)));
    ts << 1'000'000 + i * 100'000 << "\n";  // recorded at 10 fps from t = 1 s
  }
  ts.close();
  // Shift so that recorded frame 3 is due 150 ms from now: frame 0 lies more than a period (100 ms) in the past.
  const int64_t now = NowUtime();
  SourceOptions o;
  o.source = dir.string();
  o.timestamps = (dir / "timestamps.txt").string();
  o.shift_utime = now + 150'000 - 1'300'000;
  ImagesSource src(o);
  std::vector<int64_t> utimes, late;
  Frame frame;
  while (true) {
    const int64_t due = src.NextReadMonotonic();
    if (due == FrameSource::kNever) break;
    const int64_t wait = due - MonotonicUtime();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
    const ReadResult r = src.Read(&frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status != ReadStatus::kFrame) continue;
    utimes.push_back(frame.utime);
    late.push_back(NowUtime() - frame.utime);  // read when the system clock reached the frame's utime
  }
  ASSERT_EQ(utimes.size(), 7u);  // frames 1..7 (1 is 50 ms past: within one period, still played)
  EXPECT_EQ(utimes.front(), 1'100'000 + o.shift_utime);
  EXPECT_EQ(utimes.back(), 1'700'000 + o.shift_utime);
  for (std::size_t i = 1; i < late.size(); ++i) {
    EXPECT_GE(late[i], -2'000) << i;   // never early (beyond clock granularity)
    EXPECT_LT(late[i], 80'000) << i;   // and on time within a loaded machine's scheduling
  }
  fs::remove_all(dir);
}

TEST(ShiftUtime, AConsumerThatFallsBehindLosesFramesLikeACamera) {
  const fs::path dir = fs::temp_directory_path() / "rigrecon_shift_utime_slow_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream ts(dir / "timestamps.txt");
  for (int i = 0; i < 10; ++i) {
    cv::imwrite((dir / ("frame_" + std::to_string(i) + ".png")).string(), cv::Mat(8, 8, CV_8U, cv::Scalar(i * 10)));
    ts << i * 50'000 << "\n";  // 20 fps
  }
  ts.close();
  SourceOptions o;
  o.source = dir.string();
  o.timestamps = (dir / "timestamps.txt").string();
  o.shift_utime = NowUtime() + 20'000;
  ImagesSource src(o);
  Frame frame;
  int64_t read = 0, dropped = 0, last = -1;
  while (true) {
    const int64_t due = src.NextReadMonotonic();
    if (due == FrameSource::kNever) break;
    const int64_t wait = due - MonotonicUtime();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));
    const ReadResult r = src.Read(&frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status != ReadStatus::kFrame) continue;
    dropped += r.dropped;
    ++read;
    EXPECT_GT(frame.utime, last);
    last = frame.utime;
    std::this_thread::sleep_for(std::chrono::milliseconds(120));  // a consumer 2.4x slower than the recording
  }
  EXPECT_EQ(read + dropped, 10);  // every slot is either read or counted as dropped
  EXPECT_GE(dropped, 4);
  EXPECT_LE(read, 6);
  EXPECT_EQ(last, 9 * 50'000 + o.shift_utime);  // the newest due frame is the one read: the last one too
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rigrecon::capture
