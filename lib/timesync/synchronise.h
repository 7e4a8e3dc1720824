// Observations with per-camera clocks <-> the clock-offset estimator, and resampling onto the reference camera's
// timeline once the offsets are known (docs/math.md §D.2, docs/formats.md "Observations").
#pragma once

#include <string>
#include <vector>

#include "io/observations.h"
#include "timesync/time_offsets.h"

namespace rigrecon::timesync {

// The tracks of every camera listed in obs.cameras that has frames, in that order (the first is the reference):
// per point id its samples in utime order. Throws InputError for two frames of one camera with the same utime.
TimeOffsetProblem ProblemFromObservations(const io::Observations& obs);

struct SynchroniseOptions {
  // A camera covers a reference time when it lies between two of its frames at most this many frame periods
  // apart (median frame interval of that camera), with one more frame on either side. >= 1.
  double max_gap_frames = 3.5;
};

// Re-stamps every camera's frames onto the reference camera's utimes: offsets_us[k] is camera k's clock minus the
// reference camera's (problem order of ProblemFromObservations; offsets_us[0] = 0). The reference camera's frames
// are kept as they are at the utimes every other camera covers; every other camera's points are interpolated at
// reference utime + offset by 4-point cubic Lagrange interpolation on its raw samples (exact for cubics; a point
// without two samples on either side there is left out of that frame). Cameras without frames are dropped.
io::Observations SynchroniseObservations(const io::Observations& obs, const std::vector<double>& offsets_us,
                                         const SynchroniseOptions& options = {});

}  // namespace rigrecon::timesync
