// The reconstruction pipeline driven in-process with an oracle planar solver (exact answers in a random gauge
// per window): continuity in one rig frame, determinism, and the faults of issue 6 with numbers: a camera
// daemon stopping and restarting with seq 0, 10 % random drops, clock offsets of 1-3 frame periods, and
// garbage, truncated and oversized datagrams on TAGS_ channels.
#include "reconstruct/reconstructor.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <mutex>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "reconstruct/service.h"
#include "reconstruct/testing/oracle_run.h"
#include "reconstruct/testing/synthetic_rig.h"

namespace rigrecon::reconstruct {
namespace {

using testing::OracleSolver;
using testing::SceneOptions;
using testing::SyntheticRig;

using testing::RunWithOracle;
using testing::ToEvents;
using Run = testing::OracleRun;

std::unique_ptr<Run> RunPipeline(const SyntheticRig& rig, const config::RigConfig& cfg, const std::vector<Event>& events,
                                 ReconstructorOptions opt = {}) {
  return RunWithOracle(rig, cfg, events, opt);
}

RigModel TruthModel(const SyntheticRig& rig) { return testing::TruthRigModel(rig); }

struct TrajectoryError {
  double max_angle = 0;   // rad
  double max_t = 0;       // m
  double camera_rel = 0;  // after alignment
  std::size_t frames = 0;
};

// Aligns the estimate (cameras, points, trajectory) to the truth with one gauge transform (A.9) and measures.
// Trajectory errors of `s` after the alignment `al` to the truth.
void AddTrajectoryErrors(const SyntheticRig& rig, planar::PlanarMotionSolution s, const planar::PlanarAlignment& al,
                         TrajectoryError* err) {
  planar::ApplyGauge(al.gauge, &s);
  for (std::size_t f = 0; f < s.utimes.size(); ++f) {
    const auto fi = static_cast<Eigen::Index>(f);
    err->max_angle = std::max(err->max_angle, std::abs(std::remainder(s.angle[fi] - rig.Angle(s.utimes[f]), 2 * M_PI)));
    err->max_t = std::max(err->max_t, (s.t.col(fi) - rig.Translation(s.utimes[f])).norm());
  }
  err->frames += s.utimes.size();
}

TrajectoryError Score(const SyntheticRig& rig, const planar::PlanarResult& est) {
  TrajectoryError err;
  const planar::PlanarAlignment al = planar::AlignToReference(est.solution, TruthModel(rig).cameras);
  EXPECT_TRUE(al.ok) << al.message;
  if (!al.ok) return err;
  err.camera_rel = al.camera_rel_error;
  AddTrajectoryErrors(rig, est.solution, al, &err);
  return err;
}

// The published windows, expressed with the gauge that maps the final estimate to the truth.
TrajectoryError ScoreWindows(const SyntheticRig& rig, const planar::PlanarResult& est, const std::vector<planar_motion_t>& msgs) {
  TrajectoryError err;
  const planar::PlanarAlignment al = planar::AlignToReference(est.solution, TruthModel(rig).cameras);
  for (const auto& m : msgs) {
    if (m.status != 0) continue;
    planar::PlanarMotionSolution w = est.solution;
    w.utimes = m.frame_utimes;
    w.angle = Eigen::Map<const Eigen::VectorXd>(m.angle.data(), static_cast<Eigen::Index>(m.angle.size()));
    w.t.resize(2, static_cast<Eigen::Index>(m.t.size()));
    for (std::size_t f = 0; f < m.t.size(); ++f) w.t.col(static_cast<Eigen::Index>(f)) = Eigen::Vector2d(m.t[f][0], m.t[f][1]);
    AddTrajectoryErrors(rig, w, al, &err);
  }
  return err;
}

TEST(Reconstructor, NoiseFreeRunIsContinuousInOneRigFrame) {
  SceneOptions so;
  so.duration_s = 10;
  SyntheticRig rig(so);
  const auto run = RunPipeline(rig, rig.Config(30, 10), ToEvents(rig.Events()));
  ASSERT_EQ(run->estimate.status, planar::PlanarMotionStatus::kOk);
  // 10 s at 30 Hz: ~299 synchronised frames; windows from frame 30 on, every 10.
  EXPECT_GE(run->stats.synced_frames, 295);
  EXPECT_GE(run->stats.windows, 26);
  EXPECT_EQ(run->stats.windows_ok, run->stats.windows);
  EXPECT_EQ(run->stats.windows_merged, run->stats.windows);
  const TrajectoryError e = Score(rig, run->estimate);
  // Linear interpolation of the tracks between exposures (cameras are not triggered) is the only error left.
  EXPECT_LT(e.camera_rel, 1e-9);
  EXPECT_LT(e.max_angle, 2e-3);
  EXPECT_LT(e.max_t, 1e-3);
  EXPECT_GE(e.frames, static_cast<std::size_t>(run->stats.synced_frames - 2));  // every frame has a pose
  EXPECT_LT(run->estimate.rms_px, 0.05);
  // Every published window, each solved in another random gauge, lies on the same trajectory.
  const TrajectoryError w = ScoreWindows(rig, run->estimate, run->sink.planar);
  EXPECT_LT(w.max_angle, 1e-9);
  EXPECT_LT(w.max_t, 1e-9);
  EXPECT_GE(w.frames, 26u * 30u);
  // Status at 1 Hz of message time: about 10, the last one "stopping".
  EXPECT_GE(run->sink.status.size(), 9u);
  EXPECT_LE(run->sink.status.size(), 12u);
  EXPECT_EQ(run->sink.status.back().state, "stopping");
  EXPECT_EQ(run->sink.status[run->sink.status.size() - 2].state, "running");
  for (const auto& m : run->sink.planar) {
    EXPECT_EQ(m.num_frames, 30);
    EXPECT_EQ(m.num_cameras, 4);
    EXPECT_GT(m.angle_spread, 0.2);
    EXPECT_GE(m.latency_ms, 0);
  }
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Reconstructor, ReplayIsByteIdentical) {
  SceneOptions so;
  so.duration_s = 6;
  so.noise_px = 0.3;
  so.drop_probability = 0.05;
  SyntheticRig rig(so);
  const std::string dir = ::testing::TempDir();
  testing::WriteLog(dir + "/det_in.lcm", rig.Events());
  config::RigConfig cfg = rig.Config(30, 10);
  std::string out[2], json[2];
  for (int i = 0; i < 2; ++i) {
    OracleSolver oracle(&rig);
    ReplayOptions ro;
    ro.log_path = dir + "/det_in.lcm";
    ro.out_log = dir + "/det_out" + std::to_string(i) + ".lcm";
    ro.out_json = dir + "/det_out" + std::to_string(i) + ".json";
    const ReplaySummary s = RunReplay(cfg, ro, &oracle, nullptr);
    EXPECT_GT(s.planar, 10);
    EXPECT_GT(s.status, 4);
    out[i] = ReadBytes(ro.out_log);
    json[i] = ReadBytes(ro.out_json);
  }
  EXPECT_GT(out[0].size(), 10000u);
  EXPECT_TRUE(out[0] == out[1]);
  EXPECT_TRUE(json[0] == json[1]);
  EXPECT_NE(json[0].find("\"format\": \"rigrecon.planar_result/1\""), std::string::npos);
}

TEST(Reconstructor, CameraRestartDegradesThenRecoversWithinOneWindow) {
  SceneOptions so;
  so.duration_s = 14;
  so.outages = {{2, 4.0, 6.0}};  // cam2's daemon is down for 2 s, then restarts with seq 0
  SyntheticRig rig(so);
  const int F = 30, S = 10;
  const auto run = RunPipeline(rig, rig.Config(F, S), ToEvents(rig.Events()));
  const int64_t t_down = so.start_utime + 4'000'000, t_up = so.start_utime + 6'000'000;
  // Results continue while cam2 is away: windows solved with 3 cameras, all OK.
  int during = 0, during_ok = 0;
  int64_t recovered = 0;
  for (const auto& m : run->sink.planar) {
    const bool cam2_missing = m.message.find("cam2") != std::string::npos;
    if (m.utime > t_down + 200'000 && m.utime < t_up) {
      ++during;
      during_ok += m.status == 0;
      EXPECT_TRUE(cam2_missing) << m.message;
    }
    if (m.utime > t_up && !cam2_missing && recovered == 0) recovered = m.utime;
  }
  EXPECT_GE(during, 5);
  EXPECT_EQ(during_ok, during);
  // Recovery: cam2 back in the windows within one window (F frames) plus one step after the restart.
  ASSERT_GT(recovered, 0);
  const double recovery_s = static_cast<double>(recovered - t_up) * 1e-6;
  EXPECT_LE(recovery_s, (F + S) / 30.0 + 0.1) << recovery_s;
  std::printf("outage: %d windows during it (%d OK); cam2 back in the windows %.3f s after the restart\n", during,
              during_ok, recovery_s);
  // Status: degraded during the outage, running again afterwards.
  bool degraded_seen = false, running_after = false;
  for (const auto& s : run->sink.status) {
    if (s.utime > t_down + 500'000 && s.utime < t_up) degraded_seen |= s.state == "degraded";
    if (s.utime > t_up + static_cast<int64_t>(((F + S) / 30.0 + 1.0) * 1e6) && s.state != "stopping") {
      running_after = true;
      EXPECT_EQ(s.state, "running") << s.utime;
    }
  }
  EXPECT_TRUE(degraded_seen);
  EXPECT_TRUE(running_after);
  const TrajectoryError e = Score(rig, run->estimate);
  EXPECT_LT(e.max_angle, 2e-3);
  EXPECT_LT(e.max_t, 1e-3);
  EXPECT_EQ(run->estimate.solution.cameras.size(), 4u);
}

// Issue 14 item 9: a camera whose detections turn bad (here: every corner of cam3 shifted by 12 px for 3 s,
// as a forged stream or a bumped camera would) must not pull the rig estimate. The windows in which its
// residual jumps are published but not merged ("reject_camera_jump", counted as camera_residual_jump), and
// merging resumes once the bad frames have left the keyframe history (reconstruct.keyframe_history, 3 s here).
TEST(Reconstructor, CameraWhoseResidualJumpsIsNotMerged) {
  SceneOptions so;
  so.duration_s = 16;
  SyntheticRig rig(so);
  config::RigConfig cfg = rig.Config(30, 10);
  cfg.reconstruct.keyframe_history = 90;
  const int64_t clean_after = 3'000'000 + 1'100'000;  // µs: the history, then one window
  const int64_t bad_from = so.start_utime + 5'000'000, bad_to = so.start_utime + 8'000'000;
  std::vector<Event> events = ToEvents(rig.Events());
  int shifted = 0;
  for (Event& e : events) {
    if (e.channel != "TAGS_cam3") continue;
    tag_frame_t f;
    ASSERT_GT(f.decode(e.data.data(), 0, static_cast<int>(e.data.size())), 0);
    if (f.utime < bad_from || f.utime >= bad_to) continue;
    for (tag_detection_t& d : f.detections) {
      for (auto& c : d.corners) c[0] += 12.0;
      d.center[0] += 12.0;
    }
    e.data.resize(static_cast<std::size_t>(f.getEncodedSize()));
    f.encode(e.data.data(), 0, static_cast<int>(e.data.size()));
    ++shifted;
  }
  ASSERT_GT(shifted, 60);
  const auto run = RunPipeline(rig, cfg, events);
  int gated = 0, merged_after = 0;
  for (const auto& m : run->sink.planar) {
    if (m.message.find("cam3 jumped") != std::string::npos) {
      ++gated;
      EXPECT_GE(m.utime, bad_from) << m.message;
      EXPECT_LE(m.utime, bad_to + clean_after) << m.message;
    } else if (m.utime > bad_to + clean_after && m.status == 0) {
      ++merged_after;
    }
  }
  EXPECT_GE(gated, 3);
  EXPECT_EQ(run->stats.windows_gated, gated);
  EXPECT_GE(merged_after, 5);
  bool counted = false;
  for (const auto& st : run->sink.status)
    for (int i = 0; i < st.num_reject_reasons; ++i) counted |= st.reject_reasons[i] == "camera_residual_jump";
  EXPECT_TRUE(counted);
  EXPECT_GE(run->stats.windows_ok - run->stats.windows_merged, gated);
  const TrajectoryError e = Score(rig, run->estimate);
  EXPECT_LT(e.camera_rel, 1e-6);
  EXPECT_EQ(run->estimate.solution.cameras.size(), 4u);
  std::printf("camera jump: %d windows gated, %d merged after it, camera rel error %.2e\n", gated, merged_after,
              e.camera_rel);
}

TEST(Reconstructor, TenPercentDroppedFrames) {
  SceneOptions so;
  so.duration_s = 10;
  so.drop_probability = 0.10;
  so.seed = 7;
  SyntheticRig rig(so);
  const auto run = RunPipeline(rig, rig.Config(30, 10), ToEvents(rig.Events()));
  EXPECT_GE(run->stats.windows, 20);
  EXPECT_EQ(run->stats.windows_ok, run->stats.windows);
  const TrajectoryError e = Score(rig, run->estimate);
  EXPECT_LT(e.max_angle, 5e-3);
  EXPECT_LT(e.max_t, 3e-3);
  EXPECT_GE(e.frames, 270u);  // poses for ~90 % of the 299 grid times at least
  std::printf("10%% drops: %ld windows OK of %ld, %zu poses, max angle error %.2e rad, max t error %.2e m\n",
              static_cast<long>(run->stats.windows_ok), static_cast<long>(run->stats.windows), e.frames, e.max_angle,
              e.max_t);
}

TEST(Reconstructor, ClockOffsetsAreRecoveredWhenConfigured) {
  SceneOptions so;
  so.duration_s = 8;
  so.clock_offset_us = {33'333, -66'667, 100'000, 50'000};  // 1-3 frame periods
  SyntheticRig rig(so);
  const auto events = ToEvents(rig.Events());
  const auto good = RunPipeline(rig, rig.Config(30, 10, /*configure_offsets=*/true), events);
  config::RigConfig unconfigured = rig.Config(30, 10, /*configure_offsets=*/false);
  unconfigured.reconstruct.clock.estimate = false;  // what they cost unestimated (clock_service_test: estimated)
  const auto bad = RunPipeline(rig, unconfigured, events);
  const TrajectoryError eg = Score(rig, good->estimate);
  EXPECT_LT(eg.max_angle, 2e-3);
  EXPECT_LT(good->estimate.rms_px, 0.05);
  // Unconfigured, the cameras see the object at different times: the poses no longer fit all cameras.
  EXPECT_GT(bad->estimate.rms_px, 20 * good->estimate.rms_px);
  EXPECT_GT(bad->estimate.rms_px, 0.5);
  std::printf("clock offsets: trajectory RMS %.4f px configured, %.3f px unconfigured; max angle error %.2e rad\n",
              good->estimate.rms_px, bad->estimate.rms_px, eg.max_angle);
}

TEST(Reconstructor, GarbageOnTagsChannelsIsRejectedAndCounted) {
  SceneOptions so;
  so.duration_s = 6;
  SyntheticRig rig(so);
  const auto clean_events = ToEvents(rig.Events());
  std::vector<Event> dirty;
  std::mt19937 rng(3);
  int garbage = 0, truncated = 0, oversized = 0, bomb = 0, unknown = 0, mismatch = 0;
  for (std::size_t i = 0; i < clean_events.size(); ++i) {
    dirty.push_back(clean_events[i]);
    if (i % 5 != 0) continue;
    Event e = clean_events[i];
    switch ((i / 5) % 5) {
      case 0: {  // random bytes
        e.data.resize(8 + rng() % 300);
        for (auto& b : e.data) b = static_cast<uint8_t>(rng());
        ++garbage;
        break;
      }
      case 1:  // a valid message cut short
        e.data.resize(e.data.size() / 2);
        ++truncated;
        break;
      case 2:  // 2 MB
        e.data.resize(2 << 20, 0xAB);
        ++oversized;
        break;
      case 3: {  // fingerprint of tag_frame_t, utime, seq, then camera_id declaring a 2e9-byte string
        e.data.assign(30, 0);
        const uint64_t hash = static_cast<uint64_t>(tag_frame_t::getHash());
        for (int b = 0; b < 8; ++b) e.data[static_cast<std::size_t>(b)] = static_cast<uint8_t>(hash >> (56 - 8 * b));
        e.data[9] = 0x06;  // utime
        e.data[24] = 0x77;  // string length 0x77359400 = 2e9 (big-endian int32)
        e.data[25] = 0x35;
        e.data[26] = 0x94;
        e.data[27] = 0x00;
        ++bomb;
        break;
      }
      case 4: {  // a well-formed frame of an unconfigured camera, or on another camera's channel
        tag_frame_t f;
        f.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
        if ((i / 25) % 2 == 0) {
          f.camera_id = "cam9";
          e.channel = "TAGS_cam9";
          ++unknown;
        } else {
          e.channel = f.camera_id == "cam0" ? "TAGS_cam1" : "TAGS_cam0";
          ++mismatch;
        }
        e.data.resize(static_cast<std::size_t>(f.getEncodedSize()));
        f.encode(e.data.data(), 0, static_cast<int>(e.data.size()));
        break;
      }
    }
    dirty.push_back(std::move(e));
  }
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  const auto clean = RunPipeline(rig, rig.Config(30, 10), clean_events);
  const auto run = RunPipeline(rig, rig.Config(30, 10), dirty);
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  std::map<std::string, int64_t> rejects(run->rejects.begin(), run->rejects.end());
  int64_t total = 0;
  for (const auto& [name, n] : rejects) total += n;
  EXPECT_EQ(total, garbage + truncated + oversized + bomb + unknown + mismatch);
  EXPECT_EQ(rejects["too_large"], oversized);
  for (const auto& [name, n] : rejects) std::printf("  %s: %ld\n", name.c_str(), static_cast<long>(n));
  EXPECT_EQ(rejects["unknown_camera"], unknown);
  EXPECT_EQ(rejects["channel_mismatch"], mismatch);
  // Random bytes (8 or more) do not carry tag_frame_t's fingerprint.
  EXPECT_EQ(rejects["wrong_type"], garbage);
  // A valid message cut in half and the length bomb: a declared length beyond the datagram.
  EXPECT_EQ(rejects["length_over_buffer"] + rejects["length_over_cap"], truncated + bomb);
  // The status message carries the same counts.
  const auto& last = run->sink.status.back();
  int64_t in_status = 0;
  for (std::size_t i = 0; i < last.reject_reasons.size(); ++i) in_status += last.reject_counts[i];
  EXPECT_EQ(in_status, total);
  // The results are those of the clean stream.
  ASSERT_EQ(run->sink.planar.size(), clean->sink.planar.size());
  EXPECT_EQ(run->estimate.solution.utimes, clean->estimate.solution.utimes);
  EXPECT_EQ(run->estimate.solution.angle, clean->estimate.solution.angle);
  // Bounded memory: the 2e9-length string and the 2 MB datagrams allocated nothing lasting.
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 100 * 1024);  // KiB
  std::printf("rejected: garbage %d truncated %d oversized %d bomb %d unknown %d mismatch %d; maxrss +%ld KiB\n",
              garbage, truncated, oversized, bomb, unknown, mismatch, after.ru_maxrss - before.ru_maxrss);
}

// Live mode solves on worker threads. Waiting for every solve after each message makes the async path
// reproduce the inline one exactly: same windows, same messages byte for byte.
TEST(Reconstructor, AsyncSolvingGivesTheInlineResultsWhenNothingIsSuperseded) {
  SceneOptions so;
  so.duration_s = 6;
  so.noise_px = 0.3;
  SyntheticRig rig(so);
  const config::RigConfig cfg = rig.Config(30, 10);
  const std::vector<Event> events = ToEvents(rig.Events());
  const auto inline_run = RunPipeline(rig, cfg, events);

  MemorySink sink;
  OracleSolver oracle(&rig);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.deterministic = true;
  opt.async_solve = true;
  Reconstructor rec(cfg, opt, &oracle, nullptr, &sink, [&now] { return now; });
  ASSERT_GE(rec.completion_fd(), 0);
  rec.Attach(&router);
  for (const Event& e : events) {
    now = e.timestamp;
    router.Dispatch(e.data.data(), e.data.size(), bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()});
    rec.WaitForSolves();
    rec.Tick();
  }
  rec.Finish();
  EXPECT_EQ(rec.stats().windows_superseded, 0);
  ASSERT_EQ(sink.planar.size(), inline_run->sink.planar.size());
  ASSERT_GT(sink.planar.size(), 10u);
  for (std::size_t i = 0; i < sink.planar.size(); ++i) {
    std::vector<uint8_t> a(static_cast<std::size_t>(sink.planar[i].getEncodedSize()));
    std::vector<uint8_t> b(static_cast<std::size_t>(inline_run->sink.planar[i].getEncodedSize()));
    sink.planar[i].encode(a.data(), 0, static_cast<int>(a.size()));
    inline_run->sink.planar[i].encode(b.data(), 0, static_cast<int>(b.size()));
    EXPECT_TRUE(a == b) << "window " << i;
  }
  EXPECT_EQ(PlanarResultJson(rec.RigEstimate(), true), PlanarResultJson(inline_run->estimate, true));
}

// A solver that holds every call until released (or 20 s pass, so a broken build fails instead of hanging).
class BlockingSolver : public PlanarWindowSolver {
 public:
  explicit BlockingSolver(PlanarWindowSolver* inner) : inner_(inner) {}
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override {
    std::unique_lock<std::mutex> lock(mu_);
    ++entered_;
    cv_.notify_all();
    cv_.wait_for(lock, std::chrono::seconds(20), [this] { return released_; });
    lock.unlock();
    return inner_->Solve(obs, options);
  }
  void Release() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = true;
    cv_.notify_all();
  }
  void Hold() {
    std::lock_guard<std::mutex> lock(mu_);
    released_ = false;
  }
  bool WaitEntered(int n) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(20), [&] { return entered_ >= n; });
  }
  int entered() {
    std::lock_guard<std::mutex> lock(mu_);
    return entered_;
  }

 private:
  PlanarWindowSolver* inner_;
  std::mutex mu_;
  std::condition_variable cv_;
  int entered_ = 0;
  bool released_ = false;
};

// The point of the workers: while a solve is stuck, every frame is still ingested and synchronised, due
// windows wait in one slot (the newest replacing older ones), and nothing is lost on the input side. Before the
// rig has an estimate, a due window is not queued behind the running solve at all (it could only start cold):
// it stays due and is taken, warm, after that solve completed.
TEST(Reconstructor, AsyncIngestNeverWaitsForASlowSolve) {
  SceneOptions so;
  so.duration_s = 10;
  SyntheticRig rig(so);
  const config::RigConfig cfg = rig.Config(30, 10);
  const std::vector<Event> events = ToEvents(rig.Events());
  const std::size_t half = events.size() / 2;
  MemorySink sink;
  OracleSolver oracle(&rig);
  BlockingSolver blocking(&oracle);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.async_solve = true;
  auto rec = std::make_unique<Reconstructor>(cfg, opt, &blocking, nullptr, &sink, [&now] { return now; });
  rec->Attach(&router);
  auto dispatch = [&](std::size_t from, std::size_t to) {
    for (std::size_t i = from; i < to; ++i) {
      const Event& e = events[i];
      now = e.timestamp;
      router.Dispatch(e.data.data(), e.data.size(), bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()});
      rec->Tick();
    }
  };
  // First half (5 s) while the first solve is held: all input went through; no rig estimate yet, so the due
  // windows were held, none queued or superseded.
  dispatch(0, half);
  ASSERT_TRUE(blocking.WaitEntered(1));
  EXPECT_EQ(blocking.entered(), 1);
  EXPECT_GE(rec->stats().synced_frames, 140);  // 5 s at 30 Hz
  EXPECT_EQ(rec->stats().windows, 0);          // nothing completed yet
  EXPECT_TRUE(sink.planar.empty());
  EXPECT_EQ(rec->stats().windows_superseded, 0);
  EXPECT_GE(rec->stats().windows_held, 100);  // every frame after the first window was due, ~5 s x 30 Hz - 30
  blocking.Release();
  rec->WaitForSolves();
  EXPECT_EQ(rec->stats().windows, 1);
  EXPECT_EQ(rec->stats().windows_ok, 1);
  // Second half with a rig estimate, the solver held again: 1 running, 1 waiting, the rest superseded
  // (5 s at step 10: ~15 windows due).
  blocking.Hold();
  dispatch(half, events.size());
  ASSERT_TRUE(blocking.WaitEntered(2));
  EXPECT_EQ(rec->stats().windows, 1);
  EXPECT_GE(rec->stats().windows_superseded, 12);
  blocking.Release();
  rec->WaitForSolves();
  EXPECT_EQ(blocking.entered(), 3);  // the first, the running one and the newest waiting one
  EXPECT_EQ(rec->stats().windows, 3);
  EXPECT_EQ(rec->stats().windows_ok, 3);
  ASSERT_EQ(sink.planar.size(), 3u);
  EXPECT_LT(sink.planar[1].utime, sink.planar[2].utime);
  // The trajectory covers every synchronised frame up to the newest one although only 3 windows were solved.
  EXPECT_GE(rec->trajectory().size(), static_cast<std::size_t>(rec->stats().synced_frames - 2));
  // Stopping with nothing pending joins the workers promptly.
  rec->Finish(/*solve_pending=*/false);
  EXPECT_EQ(sink.status.back().state, "stopping");
  rec.reset();
}

// A planar solver that takes 30 ms, and a reference-plane solver (10 ms) that notes whether a planar solve was
// running when it started or ended.
class TimedPlanar : public PlanarWindowSolver {
 public:
  explicit TimedPlanar(PlanarWindowSolver* inner) : inner_(inner) {}
  planar::PlanarResult Solve(const io::Observations& obs, const planar::PlanarPipelineOptions& options) override {
    ++running;
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    planar::PlanarResult r = inner_->Solve(obs, options);
    --running;
    return r;
  }
  std::atomic<int> running{0};

 private:
  PlanarWindowSolver* inner_;
};
class OverlapProbe : public RefplaneWindowSolver {
 public:
  explicit OverlapProbe(const TimedPlanar* planar) : planar_(planar) {}
  refplane::RefPlaneResult Solve(const io::Observations&, const std::vector<std::string>&) override {
    ++calls;
    bool overlap = planar_->running.load() > 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    overlap = overlap || planar_->running.load() > 0;
    if (overlap) ++overlaps;
    refplane::RefPlaneResult r;
    r.status = r.linear_status = refplane::Status::kTooFewViews;
    return r;
  }
  std::atomic<int> calls{0}, overlaps{0};

 private:
  const TimedPlanar* planar_;
};

// Live, a reference-plane solve is prepared with a window but starts when that window's planar solve has
// completed: the two never share the cores (the slowest windows of the table rig were those next to a
// reference-plane solve, bench/RESULTS.md session 19), and each reference-plane result still comes.
TEST(Reconstructor, AsyncReferencePlaneSolveStartsAfterItsWindowsPlanarSolve) {
  SceneOptions so;
  so.duration_s = 8;
  SyntheticRig rig(so);
  const config::RigConfig cfg = rig.Config(30, 10);
  ASSERT_TRUE(cfg.tags.reference_id.has_value());
  const std::vector<Event> events = ToEvents(rig.Events());
  MemorySink sink;
  OracleSolver oracle(&rig);
  TimedPlanar planar(&oracle);
  OverlapProbe refplane(&planar);
  int64_t now = 0;
  bus::MessageRouter router;
  ReconstructorOptions opt;
  opt.async_solve = true;
  Reconstructor rec(cfg, opt, &planar, &refplane, &sink, [&now] { return now; });
  rec.Attach(&router);
  for (const Event& e : events) {
    now = e.timestamp;
    router.Dispatch(e.data.data(), e.data.size(), bus::ReceiveInfo{e.channel, e.timestamp, e.data.size()});
    rec.WaitForSolves();  // a window's solves finish before the next frame, as at 30 fps with 30 ms solves
    rec.Tick();
  }
  rec.Finish();
  EXPECT_GE(refplane.calls.load(), 3);  // 8 s, one every refplane_period_us (2 s)
  EXPECT_EQ(refplane.overlaps.load(), 0);
  EXPECT_EQ(static_cast<int>(sink.refplane.size()), refplane.calls.load());
  EXPECT_EQ(rec.stats().refplane_solves, refplane.calls.load());
  EXPECT_GT(rec.stats().windows_ok, 10);
}

}  // namespace
}  // namespace rigrecon::reconstruct
