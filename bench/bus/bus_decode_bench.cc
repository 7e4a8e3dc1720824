// Cost of validation before decode: SafeDecode (layout walk + lcm-gen decode) against lcm-gen's decode alone,
// for a typical tag_frame_t (8 tags) and a large planar_motion_t, in the same run.
#include <benchmark/benchmark.h>

#include "bus/safe_decode.h"
#include "bus/testing/sample_messages.h"

namespace {

using namespace rigrecon;

template <class T>
std::vector<uint8_t> Encode(const T& msg) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

planar_motion_t BigPlanar() {
  planar_motion_t m = bus::testing::MakePlanarMotion();
  m.num_frames = 60;
  m.frame_utimes.assign(60, 1);
  m.angle.assign(60, 0.1);
  m.t.assign(60, {0.1, 0.2});
  m.cameras.assign(4, bus::testing::MakeAffineCamera("cam"));
  for (auto& c : m.cameras) {
    c.num_points = 20;
    c.point_ids.assign(20, "12:0");
    c.points.assign(20, {0.1, 0.2, 0.3});
  }
  m.num_cameras = 4;
  const std::vector<double> T = m.T_camera_rig.front();
  m.T_camera_rig.assign(4, T);
  return m;
}

template <class T>
void BM_LcmGenDecode(benchmark::State& state, const T& msg) {
  const auto bytes = Encode(msg);
  for (auto _ : state) {
    T out;
    benchmark::DoNotOptimize(out.decode(bytes.data(), 0, static_cast<int>(bytes.size())));
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes.size()));
}

template <class T>
void BM_SafeDecode(benchmark::State& state, const T& msg) {
  const auto bytes = Encode(msg);
  bus::DecodeLimits limits;
  for (auto _ : state) {
    T out;
    benchmark::DoNotOptimize(bus::SafeDecode(bytes.data(), bytes.size(), limits, &out).ok());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes.size()));
}

BENCHMARK_CAPTURE(BM_LcmGenDecode, tag_frame_8_tags, bus::testing::MakeFrame("cam0", 1, 8));
BENCHMARK_CAPTURE(BM_SafeDecode, tag_frame_8_tags, bus::testing::MakeFrame("cam0", 1, 8));
BENCHMARK_CAPTURE(BM_LcmGenDecode, planar_motion_60x4x20, BigPlanar());
BENCHMARK_CAPTURE(BM_SafeDecode, planar_motion_60x4x20, BigPlanar());

}  // namespace

BENCHMARK_MAIN();
