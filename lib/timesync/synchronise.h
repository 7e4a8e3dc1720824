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
  // apart (median frame interval of that camera), with two more frames on either side. >= 1.
  double max_gap_frames = 3.5;
};

// Re-stamps every camera's frames onto the reference camera's utimes: offsets_us[k] is camera k's clock minus the
// reference camera's (problem order of ProblemFromObservations; offsets_us[0] = 0). The reference camera's frames
// are kept as they are at the utimes every other camera covers; every other camera's points are interpolated at
// reference utime + offset by 6-point Lagrange interpolation on its raw samples (exact for quintics; better than
// cubic: noise-free the reconstruction afterwards is within 1e-6 of the truth; a point without three samples on
// either side there is left out of that frame). Cameras without frames are dropped.
io::Observations SynchroniseObservations(const io::Observations& obs, const std::vector<double>& offsets_us,
                                         const SynchroniseOptions& options = {});

// Estimates the offsets from obs (reference: the first camera of ProblemFromObservations, i.e. of obs.cameras
// with frames) and, when OK, writes the synchronised observations (SynchroniseObservations) to *synchronised.
// Returns summary->IsOk(). Throws InputError only for inconsistent observations (as ProblemFromObservations).
bool EstimateAndSynchronise(const io::Observations& obs, const TimeOffsetOptions& options,
                            TimeOffsetSummary* summary, io::Observations* synchronised);

}  // namespace rigrecon::timesync
