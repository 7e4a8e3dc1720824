#include "reconstruct/clock_perspective.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>

#include "reconstruct/clock_estimator.h"

namespace rigrecon::reconstruct {

namespace {

// One entry per camera of the job's problem, without an estimate (NaN offset and std): a failed estimate's cameras.
std::vector<timesync::CameraTimeOffset> CamerasWithoutEstimate(const timesync::TimeOffsetProblem& problem) {
  std::vector<timesync::CameraTimeOffset> out(problem.cameras.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].id = problem.cameras[k].id;
    out[k].offset_us = out[k].std_us = std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace

bool AttachPerspectiveMotion(const RigModel& rig, const std::vector<FramePose>& poses,
                             const std::map<std::string, camera::CameraModel>& intrinsics, double max_offset_us,
                             ClockJob* job, int min_frames) {
  job->perspective.reset();
  ClockPerspectiveInput in;
  int64_t lo = std::numeric_limits<int64_t>::max(), hi = std::numeric_limits<int64_t>::min();
  for (const timesync::CameraTracks& c : job->problem.cameras) {
    const auto it = intrinsics.find(c.id);
    const auto rc = rig.cameras.find(c.id);
    if (it == intrinsics.end() || rc == rig.cameras.end() || !rc->second.perspective) return false;
    in.intrinsics.push_back(it->second);
    planar::PerspectiveCameraSolution cam;
    cam.id = c.id;
    cam.T_camera_rig = rc->second.perspective->T_camera_rig;
    cam.point_ids = rc->second.point_ids;
    cam.points = rc->second.points;
    in.motion.cameras.push_back(std::move(cam));
    for (const timesync::PointTrack& p : c.points)
      if (!p.samples.empty()) {
        lo = std::min(lo, p.samples.front().utime);
        hi = std::max(hi, p.samples.back().utime);
      }
  }
  // The longest run of consecutive poses inside the span (a frame without a pose breaks it).
  std::vector<const FramePose*> inside;
  for (const FramePose& p : poses)
    if (p.utime >= lo && p.utime <= hi && std::isfinite(p.angle) && p.t.allFinite()) inside.push_back(&p);
  if (static_cast<int>(inside.size()) < min_frames) return false;
  std::vector<double> steps;
  for (std::size_t i = 1; i < inside.size(); ++i) steps.push_back(static_cast<double>(inside[i]->utime - inside[i - 1]->utime));
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double median = steps[steps.size() / 2];
  std::size_t best_begin = 0, best_len = 0;
  for (std::size_t b = 0; b < inside.size();) {
    std::size_t e = b + 1;
    while (e < inside.size() && static_cast<double>(inside[e]->utime - inside[e - 1]->utime) <= 1.5 * median) ++e;
    if (e - b > best_len) best_len = e - b, best_begin = b;
    b = e;
  }
  if (static_cast<int>(best_len) < min_frames) return false;
  in.motion.angle.resize(static_cast<Eigen::Index>(best_len));
  in.motion.t.resize(2, static_cast<Eigen::Index>(best_len));
  for (std::size_t i = 0; i < best_len; ++i) {
    const FramePose& p = *inside[best_begin + i];
    in.motion.utimes.push_back(p.utime);
    in.motion.angle[static_cast<Eigen::Index>(i)] = p.angle;
    in.motion.t.col(static_cast<Eigen::Index>(i)) = p.t;
  }
  in.options.max_offset_us = max_offset_us;
  in.options.Check();
  job->perspective = std::move(in);
  return true;
}

void RefineClockJobInPerspective(ClockJob* job) {
  if (!job->perspective || job->problem.cameras.size() < 2) return;
  ClockPerspectiveInput& in = *job->perspective;
  timesync::TimeOffsetSummary& s = job->summary;
  const std::size_t K = job->problem.cameras.size();
  // Start and degeneracy: the scan of each camera's corrections against the motion (docs/math.md §D.5).
  const timesync::MotionCurve curve(in.motion.utimes, in.motion.angle, in.motion.t, in.options.tangent_points);
  std::vector<double> corrections(K, 0.0);
  for (std::size_t k = 1; k < K; ++k) {
    const timesync::OffsetScan scan = timesync::ScanOffset(job->problem.cameras[k], in.intrinsics[k], curve,
                                                           -in.options.max_offset_us, in.options.max_offset_us);
    if (!scan.ok || !(scan.contrast >= in.options.min_scan_contrast)) {
      s = timesync::TimeOffsetSummary{};
      s.cameras = CamerasWithoutEstimate(job->problem);
      s.status = scan.ok ? timesync::TimeOffsetStatus::kOffsetsUnobservable : timesync::TimeOffsetStatus::kTooFewPoints;
      s.message = scan.ok ? "perspective scan: camera '" + job->problem.cameras[k].id +
                                "': the motion is (nearly) invariant under time shifts (docs/math.md §D.2)"
                          : "perspective scan: " + scan.message;
      return;
    }
    corrections[k] = scan.offset_us;
  }
  planar::PerspectivePlanarSolution solution = in.motion;
  timesync::TimeOffsetSummary ps;
  timesync::RefineOffsetsInBundleAdjustment(job->problem, in.intrinsics, in.options, 0, &solution, &corrections, &ps);
  ps.message = "perspective (docs/math.md §D.5)" + (ps.message.empty() ? std::string() : ": " + ps.message);
  s = ps;
}

bool AttachTracksStart(const planar::PlanarPipelineOptions& calibrated, double max_offset_us, ClockJob* job) {
  job->from_tracks.reset();
  if (calibrated.camera_model != planar::PlanarCameraModel::kPerspective) return false;
  ClockTracksInput in;
  for (const timesync::CameraTracks& c : job->problem.cameras) {
    const auto it = calibrated.intrinsics.find(c.id);
    if (it == calibrated.intrinsics.end()) return false;
    in.intrinsics.push_back(it->second);
  }
  in.solve = calibrated;
  in.options.max_offset_us = max_offset_us;
  in.options.Check();
  job->from_tracks = std::move(in);
  return true;
}

void EstimateClockJobFromTracks(ClockJob* job) {
  if (!job->from_tracks) return;
  ClockTracksInput& in = *job->from_tracks;
  timesync::PerspectiveOffsetSummary ps;
  std::vector<double> offsets;
  planar::PerspectivePlanarSolution solution;
  try {
    timesync::EstimatePerspectiveOffsetsFromTracks(job->problem, in.intrinsics, in.options, in.solve, &ps, &offsets,
                                                   &solution);
  } catch (const std::exception& e) {  // documented not to throw; a bug here must not end the service
    ps.offsets = timesync::TimeOffsetSummary{};
    ps.offsets.status = timesync::TimeOffsetStatus::kNumericalFailure;
    ps.offsets.message = std::string("internal error: ") + e.what();
  }
  job->summary = ps.offsets;
  if (job->summary.cameras.empty()) job->summary.cameras = CamerasWithoutEstimate(job->problem);  // failed early
  job->summary.start_ms = ps.start_ms;
  job->summary.total_ms = ps.total_ms;
  job->summary.message = "from the tracks (docs/math.md §D.5)" +
                         (job->summary.message.empty() ? std::string() : ": " + job->summary.message);
}

}  // namespace rigrecon::reconstruct
