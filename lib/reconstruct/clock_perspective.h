// The live clock estimate refined in the perspective model (docs/math.md §D.5, "Live"): when every camera has
// intrinsics, an estimate's job (clock_estimator.h) also carries the motion the service already has -- the
// published trajectory (one pose per synchronised frame, rig clock) over the job's span and the accumulated rig
// estimate's camera poses and points -- and Execute (the clock lane) then runs, after the subspace estimate of
// §D.2, the scan of §D.5 against that motion (start and degeneracy) and the bundle adjustment with the offsets as
// parameters; its result replaces the subspace estimate's. The corrections are relative to the offsets in use,
// so repeated estimates alternate with the service's own solves (the next trajectory is built on the new offsets).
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

// Execute's perspective step (clock lane; never throws): replaces job->summary by the perspective estimate when
// job->perspective is set and the subspace estimate did not find the motion degenerate.
void RefineClockJobInPerspective(ClockJob* job);

}  // namespace rigrecon::reconstruct
