// The live clock estimate of a calibrated rig in the perspective model (docs/math.md §D.5, "Live"): every camera has
// intrinsics, and the affine subspace estimate of §D.2 (biased or failing on near rigs) does not run. Two kinds of
// estimate (clock_estimator.h's job):
//   - against the service's motion, once the offsets in use are verified: the job carries the published trajectory
//     (one pose per synchronised frame, rig clock) over its span and the accumulated rig estimate's camera poses
//     and points; Execute (the clock lane) runs the scan of §D.5 against that motion (start and degeneracy) and
//     the bundle adjustment with the offsets as parameters. The corrections are relative to the offsets in use, so
//     repeated estimates alternate with the service's own solves (the next trajectory is built on the new offsets);
//   - from the raw tracks alone (the live start, below) before that, or while the service has no usable motion.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "camera/camera_model.h"
#include "reconstruct/continuity.h"
#include "timesync/perspective_offsets.h"

namespace rigrecon::reconstruct {

struct ClockJob;

// What Execute needs for the perspective refinement (ClockJob::perspective).
struct ClockPerspectiveInput {
  planar::PerspectivePlanarSolution motion;      // rig clock; cameras in the job's problem order
  std::vector<camera::CameraModel> intrinsics;   // the job's problem order
  timesync::PerspectiveOffsetOptions options;
};

// Fills job->perspective from the trajectory poses and the rig model when every camera of the job's problem has
// intrinsics and a perspective pose in `rig`, and the poses give a run of at least `min_frames` consecutive
// synchronised frames (spacing at most 1.5 median intervals) inside the job's span (the longest such run is used).
// Returns whether it did.
bool AttachPerspectiveMotion(const RigModel& rig, const std::vector<FramePose>& poses,
                             const std::map<std::string, camera::CameraModel>& intrinsics, double max_offset_us,
                             ClockJob* job, int min_frames = 45);

// Execute's step for a job with `perspective` (clock lane; never throws): job->summary becomes the estimate against
// the motion (or the scan's degeneracy verdict).
void RefineClockJobInPerspective(ClockJob* job);

// The live start (docs/math.md §D.5 "Live start"): until a first estimate has been applied or confirmed, the
// service's motion is built on unverified clocks -- a camera further off than reconstruct.sync_tolerance_us never
// synchronises and is missing from the rig estimate, one inside it distorts the estimate -- and on a near rig the
// subspace estimate of §D.2 is biased or does not converge. Such an estimate then comes from the raw tracks alone,
// as in the batch tool: one camera alone solved in the perspective model, every other camera scanned against its
// motion, one bundle adjustment with the offsets as parameters (timesync::EstimatePerspectiveOffsetsFromTracks).
struct ClockTracksInput {
  std::vector<camera::CameraModel> intrinsics;  // the job's problem order
  planar::PlanarPipelineOptions solve;          // perspective, tag size: the single-camera solve of the start
  timesync::PerspectiveOffsetOptions options;
};

// Fills job->from_tracks when every camera of the job's problem has intrinsics in `calibrated` (the service's
// perspective options, UsePerspectiveWhereCalibrated). Returns whether it did.
bool AttachTracksStart(const planar::PlanarPipelineOptions& calibrated, double max_offset_us, ClockJob* job);

// Execute's step for a job with from_tracks (clock lane; never throws): job->summary becomes the estimate from the
// tracks (corrections of the offsets in use, relative to the job's first camera).
void EstimateClockJobFromTracks(ClockJob* job);

}  // namespace rigrecon::reconstruct
