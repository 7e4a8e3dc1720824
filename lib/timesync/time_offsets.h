// Camera clock offsets estimated from the image tracks alone (no correspondences between cameras), from the
// 5-D motion subspace of planar motion (Angst & Pollefeys, ECCV 2010, Eq 3; docs/math.md §A.0 and §D.2).
//
// Model (docs/math.md §D.2). Every image coordinate track of every camera is a linear combination of the same
// five motion functions m(T) = [cos alpha(T), sin alpha(T), t1(T), t2(T), 1] of rig time T. Camera k stamps a
// frame exposed at rig time T with its own clock as tau = T + c_k; relative to the reference camera (index 0,
// the first camera of the problem) its offset is d_k = c_k - c_0, so its sample stamped tau is the motion at
// reference-clock time tau - d_k. The motion subspace is modelled as five cubic B-splines with uniform knots
// (Phi, J x 5 coefficients: basis row b(T), 1 x J, so m(T) ~ b(T) Phi up to an invertible 5x5 map), shared by all
// cameras; track column c of camera k (a point's u or v) is y_c(tau) = b(tau - d_k) Phi a_c, a_c a 5-vector.
// Every raw sample enters once at its own time (nothing is resampled onto a common timeline: that is biased,
// §D.2 "the trap"); the fit minimises the sum of squared pixel residuals over {d_k, Phi, a_c} by Gauss-Newton /
// Levenberg-Marquardt with the a_c eliminated in closed form (variable projection; Kaufman's Jacobian, whose
// normal matrix is the exact Schur complement of the full Gauss-Newton matrix). The 25-dimensional gauge
// Phi -> Phi G is fixed by a penalty on the directions Phi_0 dG (no effect on the offsets' block).
// Start: the camera with the most points ("anchor") alone gives a first Phi (rank-5 SVD of its tracks, fitted
// by the splines); every other camera's offset relative to it is found by a 1-D scan of the residual outside
// that subspace, then everything is refined jointly.
//
// Variance: cov(d) = sigma^2 [S_d]^-1 with S_d the offsets' block of the Gauss-Newton information after
// eliminating Phi (Schur complement) and sigma^2 estimated from the residual (§D.2). Observability of camera k:
// 1 / (H_dd[k,k] [S_d^-1]_kk), the share of its offset's information that the subspace cannot absorb (1 = none
// absorbed; 0 = a shift of its tracks is explained by a change of the motion functions: degenerate motion).
//
// Real-time use: EstimateTimeOffsets never throws for any data (only Options::Check() throws, for bad options).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rigrecon::timesync {

// One image of one point by one camera, stamped with that camera's clock.
struct TrackSample {
  int64_t utime = 0;  // µs, the camera's own clock
  double u = 0.0;     // px
  double v = 0.0;     // px
};

struct PointTrack {
  std::string id;
  std::vector<TrackSample> samples;  // strictly increasing utime
};

struct CameraTracks {
  std::string id;
  std::vector<PointTrack> points;
};

struct TimeOffsetProblem {
  std::vector<CameraTracks> cameras;  // cameras[0] is the reference (offset 0)
};

struct TimeOffsetOptions {
  // Bound on |d_k| (µs) relative to the reference camera; an estimate that reaches it is OFFSET_OUT_OF_RANGE.
  double max_offset_us = 200000.0;
  // Knot spacing of the cubic B-splines, in frame periods (median sample interval of all cameras). > 0.
  double knot_spacing_frames = 3.0;
  // Start scan step, in frame periods. In (0, 1].
  double scan_step_frames = 0.125;
  int max_iterations = 20;              // Levenberg-Marquardt iterations per round, >= 1
  double offset_tolerance_us = 1e-4;    // stop when every offset step is below this (µs), > 0
  // A camera whose 1-sigma std exceeds this (µs), or whose observability (header) is below min_observability,
  // makes the result OFFSETS_UNOBSERVABLE. > 0, and in (0, 1).
  double max_std_us = 2000.0;
  double min_observability = 1e-3;
  // Noise floor (px) of the std: the residual sigma used for the std is max(residual sigma, this). >= 0.
  double min_noise_sigma_px = 1e-3;
  int min_samples_per_point = 8;        // shorter tracks are ignored, >= 4

  void Check() const;  // throws rigrecon::InputError naming the bad field
};

enum class TimeOffsetStatus {
  kOk,
  kInvalidInput,          // no cameras, non-finite pixels, utimes not increasing
  kTooFewPoints,          // a camera without a usable track, or no camera with >= 3 points for the start
  kTooShortOverlap,       // the cameras' time spans (after the start offsets) overlap by too little
  kOffsetsUnobservable,   // the motion does not fix the offsets (degenerate motion, docs/math.md §D.2)
  kOffsetOutOfRange,      // an estimate reached max_offset_us
  kNoConvergence,         // the iteration did not converge
  kNumericalFailure,      // a step that must succeed for valid data did not
};
const char* StatusName(TimeOffsetStatus status);  // "OK", "OFFSETS_UNOBSERVABLE", ...

struct CameraTimeOffset {
  std::string id;
  double offset_us = 0.0;      // this camera's clock minus the reference camera's (reference: 0)
  double std_us = 0.0;         // 1-sigma marginal (reference: 0)
  double observability = 1.0;  // in [0, 1] (header); reference: 1
  int num_points = 0;          // tracks used
  int num_samples = 0;         // samples used
};

struct TimeOffsetSummary {
  TimeOffsetStatus status = TimeOffsetStatus::kNumericalFailure;
  std::string message;
  std::vector<CameraTimeOffset> cameras;  // problem order; filled (best estimate) also when not OK if any

  int num_knots = 0;              // J
  int motion_rank = 0;            // dimension of the motion subspace used (5 for generic motion)
  int num_samples = 0;            // samples used in the joint fit
  int iterations = 0;             // Levenberg-Marquardt iterations (all rounds)
  int rounds = 0;                 // sample selections (a new one when an offset moved far from its start)
  double frame_period_us = 0.0;   // median sample interval
  double rms_px = 0.0;            // residual RMS per coordinate of the joint fit
  double noise_sigma_px = 0.0;    // residual sigma (dof-corrected) used for the std
  double start_rms_px = 0.0;

  // Timings (ms).
  double start_ms = 0.0;
  double refine_ms = 0.0;
  double total_ms = 0.0;

  bool IsOk() const { return status == TimeOffsetStatus::kOk; }
  std::string BriefReport() const;  // one line: status, offsets +- std, timings
};

// Estimates the offsets. Returns summary->IsOk(). Never throws for any data. options must have passed Check().
bool EstimateTimeOffsets(const TimeOffsetProblem& problem, const TimeOffsetOptions& options,
                         TimeOffsetSummary* summary);

}  // namespace rigrecon::timesync
