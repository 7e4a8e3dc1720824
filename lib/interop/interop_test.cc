// Importers: capture JSON lines, lcm-logs through the validating router, apriltag_ros / TagSLAM-style CSV and
// JSON, and the tag roles of the batch solvers.
#include <cstdio>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "common/check.h"
#include "interop/detections.h"
#include "interop/tag_roles.h"
#include "io/json_util.h"

namespace rigrecon::interop {
namespace {

std::string Temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

tag_frame_t Frame(const std::string& cam, int64_t utime, std::vector<int> ids) {
  tag_frame_t f{};
  f.utime = utime;
  f.camera_id = cam;
  f.width = 640;
  f.height = 480;
  for (int id : ids) {
    tag_detection_t d{};
    d.id = id;
    d.utime = utime;
    const double x = 100 + 10 * id, y = 200;
    const double c[4][2] = {{x, y + 8}, {x + 8, y + 8}, {x + 8, y}, {x, y}};
    for (int k = 0; k < 4; ++k) d.corners[k][0] = c[k][0], d.corners[k][1] = c[k][1];
    d.center[0] = x + 4;
    d.center[1] = y + 4;
    f.detections.push_back(d);
  }
  f.num_detections = static_cast<int32_t>(f.detections.size());
  return f;
}

TEST(Interop, CaptureJsonLinesBecomeObservations) {
  const std::string text =
      R"({"camera":"cam0","seq":0,"utime":1000,"source":"a.png","detections":[{"id":3,"hamming":0,"margin":80.5,)"
      R"("center":[14.0,24.0],"corners":[[10,28],[18,28],[18,20],[10,20]]}]})"
      "\n\n"
      R"({"camera":"cam1","seq":0,"utime":1010,"source":"b.png","detections":[]})"
      "\n";
  const auto frames = ParseCaptureJsonLines(text, "caps.jsonl");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].detections[0].id, 3);
  EXPECT_FLOAT_EQ(frames[0].detections[0].decision_margin, 80.5f);
  const io::Observations obs = TagFramesToObservations(frames);
  ASSERT_EQ(obs.cameras.size(), 2u);
  ASSERT_EQ(obs.frames.size(), 2u);
  EXPECT_EQ(obs.frames[0].points.size(), 5u);
  EXPECT_EQ(obs.frames[0].points.at("3:0"), Eigen::Vector2d(10, 28));
  EXPECT_EQ(obs.frames[0].points.at("3:c"), Eigen::Vector2d(14, 24));
  // The file goes through LoadObservationsAnyFormat by content.
  const io::Observations again = LoadObservationsAnyFormat(Temp("caps.jsonl", text));
  EXPECT_EQ(again.frames.size(), 2u);
  try {
    ParseCaptureJsonLines(text + "{\"camera\": \"cam0\"}\n", "caps.jsonl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("caps.jsonl line 4"), std::string::npos) << e.what();
  }
}

TEST(Interop, LcmLogGoesThroughTheValidatingRouter) {
  const std::string path = ::testing::TempDir() + "/in.lcm";
  {
    lcm::LogFile log(path, "w");
    ASSERT_TRUE(log.good());
    auto write = [&](const std::string& channel, const std::vector<uint8_t>& data, int64_t t) {
      lcm::LogEvent e{};
      e.timestamp = t;
      e.channel = channel;
      e.datalen = static_cast<int32_t>(data.size());
      e.data = const_cast<uint8_t*>(data.data());
      ASSERT_EQ(log.writeEvent(&e), 0);
    };
    auto encode = [](const tag_frame_t& f) {
      std::vector<uint8_t> b(static_cast<std::size_t>(f.getEncodedSize()));
      f.encode(b.data(), 0, static_cast<int>(b.size()));
      return b;
    };
    write("TAGS_cam0", encode(Frame("cam0", 1000, {1, 2})), 2000);
    write("TAGS_cam0", {1, 2, 3, 4, 5, 6, 7, 8, 9}, 2100);            // garbage: rejected by SafeDecode
    write("TAGS_cam1", encode(Frame("cam0", 1100, {1})), 2200);       // channel and camera disagree: rejected
    write("PLANAR_MOTION", {0, 0, 0}, 2300);                           // not a tags channel: ignored
    write("TAGS_cam1", encode(Frame("cam1", 1200, {1})), 2400);
  }
  LogReadSummary s;
  const auto frames = ReadLcmLogTagFrames(path, {}, &s);
  EXPECT_EQ(s.events, 5);
  EXPECT_EQ(s.accepted, 2);
  EXPECT_EQ(s.rejected, 2);
  ASSERT_EQ(frames.size(), 2u);
  const io::Observations obs = LoadObservationsAnyFormat(path);
  ASSERT_EQ(obs.cameras.size(), 2u);
  EXPECT_EQ(obs.cameras[0].width, 640);
  EXPECT_EQ(obs.frames[0].points.size(), 10u);
  // Channel names with a prefix: nothing on the plain TAGS_ channels.
  EXPECT_THROW(LoadObservationsAnyFormat(path, {"RIG_", ""}), InputError);
}

TEST(Interop, ForeignCsvGroupsSightingsIntoFrames) {
  const std::string csv =
      "# exported from a TagSLAM bag\n"
      "time,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3\n"
      "12.5,cam_left,4,10,28,18,28,18,20,10,20\n"
      "12.5,cam_left,5,30,28,38,28,38,20,30,20\n"
      "12.5,cam_right,4,110,28,118,28,118,20,110,20\n"
      "12.533333,cam_left,4,11,28,19,28,19,20,11,20\n";
  ForeignOptions o;
  o.pixel_offset = 0.5;
  const auto frames = ParseForeignDetections(csv, "dets.csv", o);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].camera_id, "cam_left");
  EXPECT_EQ(frames[0].utime, 12'500'000);
  EXPECT_EQ(frames[0].num_detections, 2);
  EXPECT_EQ(frames[2].utime, 12'533'333);
  EXPECT_EQ(frames[2].seq, 1);
  EXPECT_DOUBLE_EQ(frames[0].detections[0].corners[0][0], 10.5);
  // No centre column: the diagonals' intersection (the square's centre).
  EXPECT_DOUBLE_EQ(frames[0].detections[0].center[0], 14.5);
  EXPECT_DOUBLE_EQ(frames[0].detections[0].center[1], 24.5);
  try {
    ParseForeignDetections("time,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3\n1.0,c,4,1,2,3,4,5,6,7,oops\n", "d.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "d.csv line 2: 'oops' is not a number");
  }
  EXPECT_THROW(ParseForeignDetections("time,camera,x0\n", "d.csv"), InputError);
}

TEST(Interop, ForeignJsonWithRosHeaders) {
  const std::string json = R"([
    {"header": {"stamp": {"sec": 3, "nanosec": 500000000}, "frame_id": "cam0"},
     "detections": [{"id": [7], "corners": [[1, 9], [9, 9], [9, 1], [1, 1]], "center": [5, 5]}]},
    {"time": 3.6, "camera": "cam0", "id": 8, "corners": [[1, 9], [9, 9], [9, 1], [1, 1]]}])";
  const auto frames = ParseForeignDetections(json, "d.json");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].utime, 3'500'000);
  EXPECT_EQ(frames[0].detections[0].id, 7);
  EXPECT_EQ(frames[1].utime, 3'600'000);
  EXPECT_DOUBLE_EQ(frames[1].detections[0].center[0], 5);
  EXPECT_THROW(ParseForeignDetections(R"([{"time": 1, "camera": "c", "id": 1, "corners": [[1, 2]]}])", "d.json"),
               InputError);
}

TEST(Interop, TagRolesSelectTheObjectTags) {
  io::Observations obs = TagFramesToObservations({Frame("cam0", 1000, {1, 2, 20}), Frame("cam0", 2000, {20})});
  obs.tags = io::TagRoles{{1, 2}, {}, 20};
  // Round trip of "tags" through the observations file.
  const std::string path = Temp("roles.json", io::ObservationsToJson(obs));
  const io::Observations back = io::ReadObservations(path);
  ASSERT_TRUE(back.tags);
  EXPECT_EQ(back.tags->object_ids, (std::vector<int>{1, 2}));
  EXPECT_EQ(back.tags->reference_id, 20);

  std::string note;
  SolveInput in{path, "", ""};
  io::Observations kept = LoadSolveInput(in, true, &note);
  ASSERT_EQ(kept.frames.size(), 1u);  // the second frame saw only the static tag
  EXPECT_EQ(kept.frames[0].points.size(), 10u);
  EXPECT_NE(note.find("observations' tags.object_ids"), std::string::npos);
  in.object_ids = "2";
  kept = LoadSolveInput(in, true, &note);
  EXPECT_EQ(kept.frames[0].points.size(), 5u);
  EXPECT_NE(note.find("--object-ids"), std::string::npos);
  EXPECT_EQ(LoadSolveInput(in, false).frames.size(), 2u);

  EXPECT_EQ(ParseIdList("0-3,9", "ids"), (std::set<int>{0, 1, 2, 3, 9}));
  EXPECT_THROW(ParseIdList("a", "ids"), InputError);
  EXPECT_THROW(ParseIdList("5-2", "ids"), InputError);
  in.object_ids = "99";
  EXPECT_THROW(LoadSolveInput(in, true), InputError);
}

// Unsynchronised cameras (a live log): resampled on one grid, a point moving linearly is interpolated exactly.
TEST(Interop, UnsynchronisedCamerasAreResampledToCommonTimes) {
  io::Observations obs;
  obs.cameras = {{"cam0", 640, 480, std::nullopt, {}}, {"cam1", 640, 480, std::nullopt, {}}};
  auto u = [](int64_t t) { return 100.0 + 0.001 * static_cast<double>(t - 1'000'000); };  // px, linear in time
  for (int i = 0; i < 30; ++i) {
    const int64_t t0 = 1'000'000 + 33'333 * i, t1 = t0 + 11'000;  // cam1 exposes 11 ms later
    obs.frames.push_back({t0, "cam0", {{"1:0", {u(t0), 50.0}}}});
    obs.frames.push_back({t1, "cam1", {{"1:0", {u(t1), 60.0}}}});
  }
  const io::Observations r = ResampleToCommonTimes(obs);
  ASSERT_GT(r.frames.size(), 50u);
  std::map<int64_t, int> per_time;
  for (const auto& f : r.frames) {
    ++per_time[f.utime];
    EXPECT_NEAR(f.points.at("1:0").x(), u(f.utime), 1e-6) << f.camera << " " << f.utime;
  }
  int both = 0;
  for (const auto& [t, n] : per_time) both += n == 2;
  EXPECT_GT(both, 25);
  // Already synchronous: unchanged.
  io::Observations same;
  same.cameras = obs.cameras;
  same.frames = {{5, "cam0", {{"1:0", {1, 2}}}}, {5, "cam1", {{"1:0", {3, 4}}}}};
  EXPECT_EQ(ResampleToCommonTimes(same).frames.size(), 2u);
  // --raw-times: every camera keeps its own times and pixels.
  SyncSettings raw;
  raw.resample = false;
  const io::Observations kept = ResampleToCommonTimes(obs, raw);
  ASSERT_EQ(kept.frames.size(), obs.frames.size());
  for (std::size_t i = 0; i < kept.frames.size(); ++i) {
    EXPECT_EQ(kept.frames[i].utime, obs.frames[i].utime);
    EXPECT_EQ(kept.frames[i].points.at("1:0"), obs.frames[i].points.at("1:0"));
  }
}

}  // namespace
}  // namespace rigrecon::interop
