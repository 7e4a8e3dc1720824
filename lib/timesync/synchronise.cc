#include "timesync/synchronise.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/check.h"

namespace rigrecon::timesync {

TimeOffsetProblem ProblemFromObservations(const io::Observations& obs) {
  std::map<std::string, std::map<int64_t, const io::ObservationFrame*>> by_camera;
  for (const auto& f : obs.frames)
    if (!by_camera[f.camera].emplace(f.utime, &f).second)
      throw InputError("observations: camera '" + f.camera + "' has two frames with utime " + std::to_string(f.utime));
  TimeOffsetProblem p;
  for (const auto& c : obs.cameras) {
    const auto it = by_camera.find(c.id);
    if (it == by_camera.end() || it->second.empty()) continue;
    CameraTracks cam;
    cam.id = c.id;
    std::map<std::string, PointTrack> points;
    for (const auto& [u, f] : it->second)
      for (const auto& [pid, uv] : f->points) {
        PointTrack& pt = points[pid];
        pt.id = pid;
        pt.samples.push_back({u, uv.x(), uv.y()});
      }
    for (auto& [pid, pt] : points) cam.points.push_back(std::move(pt));
    p.cameras.push_back(std::move(cam));
  }
  return p;
}

namespace {

constexpr int kTaps = 6;  // Lagrange interpolation through 6 samples: exact for quintics

// Lagrange interpolation at x through (t[i], y[i]), i = 0..kTaps-1.
Eigen::Vector2d Lagrange(const double t[kTaps], const Eigen::Vector2d y[kTaps], double x) {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (int i = 0; i < kTaps; ++i) {
    double w = 1.0;
    for (int j = 0; j < kTaps; ++j)
      if (j != i) w *= (x - t[j]) / (t[i] - t[j]);
    r += w * y[i];
  }
  return r;
}

double MedianInterval(const std::vector<int64_t>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(static_cast<double>(t[i] - t[i - 1]));
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

// Index i with t[i] < x < t[i+1], kTaps/2 samples on either side, t[i+1] - t[i] <= max_gap; -1 if none. Exact
// hits: *exact.
int Bracket(const std::vector<int64_t>& t, double x, double max_gap, int* exact) {
  *exact = -1;
  const auto it = std::lower_bound(t.begin(), t.end(), static_cast<int64_t>(std::ceil(x)));
  if (it != t.end() && static_cast<double>(*it) == x) {
    *exact = static_cast<int>(it - t.begin());
    return *exact;
  }
  const int i = static_cast<int>(it - t.begin()) - 1;  // t[i] < x < t[i+1]
  if (i < kTaps / 2 - 1 || i + kTaps / 2 >= static_cast<int>(t.size())) return -1;
  if (static_cast<double>(t[static_cast<std::size_t>(i + 1)] - t[static_cast<std::size_t>(i)]) > max_gap) return -1;
  return i;
}

}  // namespace

io::Observations SynchroniseObservations(const io::Observations& obs, const std::vector<double>& offsets_us,
                                         const SynchroniseOptions& options) {
  const TimeOffsetProblem p = ProblemFromObservations(obs);
  RIGRECON_CHECK_EQ(p.cameras.size(), offsets_us.size());
  io::Observations out;
  for (const auto& cam : p.cameras) out.cameras.push_back(*obs.FindCamera(cam.id));
  if (p.cameras.empty()) return out;
  // Frame times per camera, and per point its times and pixels.
  struct Track {
    std::vector<int64_t> t;
    std::vector<Eigen::Vector2d> y;
  };
  std::vector<std::vector<int64_t>> frame_times(p.cameras.size());
  std::vector<double> max_gap(p.cameras.size());
  std::vector<std::map<std::string, Track>> tracks(p.cameras.size());
  for (std::size_t k = 0; k < p.cameras.size(); ++k) {
    for (const auto& pt : p.cameras[k].points) {
      Track& tr = tracks[k][pt.id];
      for (const auto& s : pt.samples) {
        tr.t.push_back(s.utime);
        tr.y.emplace_back(s.u, s.v);
        frame_times[k].push_back(s.utime);
      }
    }
    std::sort(frame_times[k].begin(), frame_times[k].end());
    frame_times[k].erase(std::unique(frame_times[k].begin(), frame_times[k].end()), frame_times[k].end());
    max_gap[k] = options.max_gap_frames * MedianInterval(frame_times[k]);
  }
  std::map<int64_t, const io::ObservationFrame*> ref_frames;
  for (const auto& f : obs.frames)
    if (f.camera == p.cameras[0].id) ref_frames[f.utime] = &f;
  for (const auto& [u, f] : ref_frames) {
    bool covered = true;
    for (std::size_t k = 1; k < p.cameras.size() && covered; ++k) {
      int exact = -1;
      covered = Bracket(frame_times[k], static_cast<double>(u) + offsets_us[k], max_gap[k], &exact) >= 0;
    }
    if (!covered) continue;
    out.frames.push_back(*f);
    for (std::size_t k = 1; k < p.cameras.size(); ++k) {
      io::ObservationFrame fr;
      fr.utime = u;
      fr.camera = p.cameras[k].id;
      const double x = static_cast<double>(u) + offsets_us[k];
      for (const auto& [pid, tr] : tracks[k]) {
        int exact = -1;
        const int i = Bracket(tr.t, x, max_gap[k], &exact);
        if (exact >= 0) {
          fr.points[pid] = tr.y[static_cast<std::size_t>(exact)];
        } else if (i >= 0) {
          double tq[kTaps];
          Eigen::Vector2d yq[kTaps];
          for (int q = 0; q < kTaps; ++q) {
            tq[q] = static_cast<double>(tr.t[static_cast<std::size_t>(i - kTaps / 2 + 1 + q)] - u);
            yq[q] = tr.y[static_cast<std::size_t>(i - kTaps / 2 + 1 + q)];
          }
          fr.points[pid] = Lagrange(tq, yq, offsets_us[k]);
        }
      }
      out.frames.push_back(std::move(fr));
    }
  }
  return out;
}

bool EstimateAndSynchronise(const io::Observations& obs, const TimeOffsetOptions& options,
                            TimeOffsetSummary* summary, io::Observations* synchronised) {
  const TimeOffsetProblem problem = ProblemFromObservations(obs);
  if (!EstimateTimeOffsets(problem, options, summary)) return false;
  std::vector<double> offsets;
  for (const auto& c : summary->cameras) offsets.push_back(c.offset_us);
  *synchronised = SynchroniseObservations(obs, offsets);
  return true;
}

}  // namespace rigrecon::timesync
