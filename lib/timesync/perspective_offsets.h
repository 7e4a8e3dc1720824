// Camera clock offsets estimated in the perspective model (docs/math.md §D.5): the affine subspace estimator of
// §D.2 (time_offsets.h) is biased by 1-3 ms or fails on near, wide, distorted rigs, where the rank-5 affine model does
// not hold. Here every raw sample of camera k (its own clock, utime tau) is predicted through the perspective model
//
//   u = K_k distort_k(X_c[0:2] / X_c[2]),  X_c = T_camera_rig_k [R(e3, al(tau - e_k)) s + (t(tau - e_k), 0); 1]
//
// with the motion (al, t) given at one camera's frames (the "clock camera") and made continuous in time by a cubic
// Hermite curve through them (MotionCurve), and the offsets e_k enter one bundle adjustment with the motion nodes,
// every camera's pose and its points (RefineOffsetsInBundleAdjustment). Std: the offsets' marginal of the
// Gauss-Newton covariance scaled by the residual sigma.
// Batch (EstimatePerspectiveOffsets): a start that does not use the affine model (one camera alone solved, every
// other camera's offset and pose from an algebraic scan against its motion, ScanOffset; degenerate motions judged
// there), the adjustment, then rounds of synchronise -> warm-started perspective solve -> adjustment until every
// offset moves by much less than its std.
//
// Real-time use: RefineOffsetsInBundleAdjustment and ScanOffset never throw for any data (Options::Check() throws
// for bad options).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"
#include "io/observations.h"
#include "planar/perspective_solver.h"
#include "planar/planar_pipeline.h"
#include "timesync/time_offsets.h"

namespace rigrecon::timesync {

// The motion of a solution as a C1 function of time (docs/math.md §D.5): per segment [T_i, T_i+1] the cubic
// Hermite interpolant of (al unwrapped, t1, t2) with node tangents M_i = sum_j w_ij P_j, the derivative at T_i of
// the Lagrange polynomial through the `tangent_points` nodes around T_i (3: Catmull-Rom, O(h^3); 5: O(h^4));
// non-uniform node spacing allowed (dropped frames). A value on segment i depends on the 6 nodes
// [Window(i), Window(i) + 5] only (linearly, with the weights of Weights()). Times: µs from origin() (the first
// node's utime), as doubles.
class MotionCurve {
 public:
  static constexpr int kWindow = 6;
  MotionCurve(const std::vector<int64_t>& utimes, const Eigen::VectorXd& angle, const Eigen::Matrix2Xd& t,
              int tangent_points = 5);
  int64_t origin() const { return origin_; }
  int num_nodes() const { return static_cast<int>(T_.size()); }
  // The segment containing time (clamped to the first / last: a time outside extrapolates the end cubic).
  int Segment(double time) const;
  // The span of the nodes: [first_time(), last_time()].
  double first_time() const { return lo_; }
  double last_time() const { return hi_; }
  double node_time(int i) const { return T_[static_cast<std::size_t>(i)]; }
  const std::array<double, 3>& node(int i) const { return P_[static_cast<std::size_t>(i)]; }  // (al, t1, t2)
  // First node of segment seg's window; needs num_nodes() >= kWindow.
  int Window(int seg) const;
  // Weights of the window's nodes in the value at `time` on segment seg: value = sum_j c_j(time) P_(Window + j),
  // c_j = h00 [j = i] + h10 h w_ij + h01 [j = i+1] + h11 h w_(i+1)j (Hermite basis h.., h = T_i+1 - T_i).
  // T may be a Ceres Jet.
  template <typename T>
  void Coefficients(int seg, const T& time, T c[kWindow]) const {
    const auto s = static_cast<std::size_t>(seg);
    const int lo = Window(seg);
    const double h = T_[s + 1] - T_[s];
    const T u = (time - T(T_[s])) / T(h);
    const T u2 = u * u, u3 = u2 * u;
    const T h00 = T(2.0) * u3 - T(3.0) * u2 + T(1.0), h10 = (u3 - T(2.0) * u2 + u) * T(h);
    const T h01 = T(-2.0) * u3 + T(3.0) * u2, h11 = (u3 - u2) * T(h);
    for (int j = 0; j < kWindow; ++j) {
      const auto n = static_cast<std::size_t>(lo + j);
      c[j] = h10 * T(Weight(s, n)) + h11 * T(Weight(s + 1, n));
      if (n == s) c[j] += h00;
      if (n == s + 1) c[j] += h01;
    }
  }
  // (al, t1, t2) at `time`.
  void Evaluate(double time, double out[3]) const;

 private:
  double Weight(std::size_t node, std::size_t of) const;  // w_(node, of): 0 outside node's stencil
  int64_t origin_ = 0;
  std::vector<double> T_;                  // node times (µs from origin)
  std::vector<std::array<double, 3>> P_;   // node values (al unwrapped, t1, t2)
  std::vector<int> stencil_lo_;            // per node: first node of its tangent stencil
  std::vector<std::vector<double>> w_;     // per node: weights of its stencil's nodes
  double lo_ = 0.0, hi_ = 0.0;
};

struct PerspectiveOffsetOptions {
  int tangent_points = 5;            // MotionCurve stencil: 3 (Catmull-Rom) or 5
  int max_iterations = 50;           // Levenberg-Marquardt iterations per adjustment, >= 1
  int max_rounds = 6;                // batch alternations (offsets -> solve -> offsets), >= 1
  // The alternation stops when every camera's offset changed by less than this fraction of its std. In (0, 1].
  double stop_std_fraction = 0.05;
  double max_offset_us = 200000.0;   // |offset| bound relative to the reference (OFFSET_OUT_OF_RANGE)
  // A camera whose std exceeds this (µs) is unobservable (OFFSETS_UNOBSERVABLE).
  double max_std_us = 2000.0;
  double min_noise_sigma_px = 1e-3;  // floor of the residual sigma used for the std, >= 0
  int min_samples = 20;              // samples (point images) per camera inside the motion's span, >= 8
  // The start's single-camera solve is accepted at most at this RMS (px; a local minimum is several px). > 0.
  double max_anchor_rms_px = 2.0;
  // The start's scan (ScanOffset): a contrast (z-score) below this is a shift-invariant motion
  // (OFFSETS_UNOBSERVABLE). > 0.
  double min_scan_contrast = 5.0;

  void Check() const;  // throws rigrecon::InputError naming the bad field
};

// One offset step (docs/math.md §D.5): a bundle adjustment of the whole perspective model with the offsets as
// parameters. `solution` (in: the start, a perspective solution whose utimes are on the reference camera's clock,
// e.g. of the tracks synchronised with the offsets; out: adjusted) gives the motion nodes (al_f, t_f) at its
// utimes, every camera's pose and points (cameras and points matched by id); every raw sample of camera k at its
// own utime tau is predicted through MotionCurve at tau - e_k, e_k its offset relative to `clock_camera` (the
// camera whose clock the solution's utimes are on; e = 0 there). offsets_us (in: start, out: estimate) is camera
// k's clock minus camera 0's (the reference), problem order; std of e_k - e_0 from the covariance. *summary: per
// camera std (sigma sqrt([H^-1]_dd), H the Gauss-Newton matrix with the gauge of docs/math.md §D.3 held) and
// observability (1 / (H_dd [H^-1]_dd), reported only); status OK, OFFSETS_UNOBSERVABLE (std above max_std_us or
// infinite: H singular), OFFSET_OUT_OF_RANGE, TOO_FEW_POINTS (a
// camera without `min_samples` samples of the solution's points), TOO_SHORT_OVERLAP (fewer than 6 frames),
// NUMERICAL_FAILURE. `intrinsics` in problem order. Never throws for any data.
bool RefineOffsetsInBundleAdjustment(const TimeOffsetProblem& problem,
                                     const std::vector<camera::CameraModel>& intrinsics,
                                     const PerspectiveOffsetOptions& options, int clock_camera,
                                     planar::PerspectivePlanarSolution* solution, std::vector<double>* offsets_us,
                                     TimeOffsetSummary* summary);

// The perspective start (docs/math.md §D.5): camera k's offset against a motion known on some clock (its nodes'
// utimes), by a scan of an algebraic residual that needs neither the camera's pose nor its points. Camera-frame
// points are linear in the motion functions, X_c(T) = M m(T), m = [cos al, sin al, t1, t2, 1] (M 3x5 per point), so
// each undistorted sample x = (x, y) at time tau gives two equations linear in M at a trial offset d:
// (M_1 - x M_3) m(tau - d) = 0, (M_2 - y M_3) m(tau - d) = 0; the residual is the smallest eigenvalue of each
// point's 15x15 normal matrix, summed over points, per sample. Scanned over [lo_us, hi_us] at half a frame, then
// at 1/8 frame about the minimum, then a parabola. `contrast`: the rise of the residual three frames away from the
// minimum, relative to the residual at it, over the relative spread sqrt(2 / n) of a mean of n squared residuals:
// a z-score (~0 or below for a shift-invariant motion, docs/math.md §D.2; >> 1 otherwise).
struct OffsetScan {
  bool ok = false;
  std::string message;
  double offset_us = 0.0;   // camera clock minus the motion's clock
  double residual = 0.0;    // at the minimum, per sample (normalised units squared)
  double contrast = 0.0;
  int num_points = 0;
  // The camera's pose and points from the algebraic fit at offset_us (docs/math.md §D.5; the start of the bundle
  // adjustment): T_camera_rig in the motion's rig frame, points in the object frame, heights relative to their mean.
  planar::PerspectiveCameraSolution camera;
};
OffsetScan ScanOffset(const CameraTracks& tracks, const camera::CameraModel& intrinsics, const MotionCurve& motion,
                      double lo_us, double hi_us);

// The tracks in undistorted pinhole pixels (x fx + cx, y fy + cy of the unprojected normalised coordinates): the
// affine estimator's start on perspective data (the lens is the larger part of the affine model error). Samples
// that do not unproject are dropped. `intrinsics` in problem order.
TimeOffsetProblem UndistortedProblem(const TimeOffsetProblem& problem,
                                     const std::vector<camera::CameraModel>& intrinsics);

struct PerspectiveOffsetSummary {
  TimeOffsetSummary start;    // the start: the anchor camera's motion and ScanOffset (offsets; std not set)
  TimeOffsetSummary offsets;  // the final perspective estimate (status, per camera offset / std)
  int anchor = 0;             // the camera (problem order) alone solved for the start: the start's clock
  int rounds = 0;             // adjustments run (the first on the anchor's clock, then on the reference's)
  std::vector<double> max_change_over_std;  // per round: max over cameras of |change| / std
  double start_ms = 0.0, solve_ms = 0.0, offsets_ms = 0.0, total_ms = 0.0;
  bool IsOk() const { return offsets.IsOk(); }
  std::string BriefReport() const;
};

// The start and the first adjustment from raw tracks (docs/math.md §D.5; the live service's estimate and the batch
// driver's first step): one camera alone solved (`solve`: tag size; every camera's intrinsics in `intrinsics`,
// problem order), every other camera scanned against its motion, then RefineOffsetsInBundleAdjustment on the anchor's
// clock. *offsets_out: camera k's clock minus camera 0's; *solution_out: the adjusted solution on the anchor's clock
// (summary->anchor). Returns summary->IsOk(). Never throws for any data.
bool EstimatePerspectiveOffsetsFromTracks(const TimeOffsetProblem& problem,
                                          const std::vector<camera::CameraModel>& intrinsics,
                                          const PerspectiveOffsetOptions& options,
                                          const planar::PlanarPipelineOptions& solve,
                                          PerspectiveOffsetSummary* summary, std::vector<double>* offsets_out,
                                          planar::PerspectivePlanarSolution* solution_out);

// Batch (docs/math.md §D.5): EstimatePerspectiveOffsetsFromTracks, then up to `options.max_rounds` - 1 rounds of
// synchronise -> SolvePlanarWindow (`solve`: perspective, warm-started from the last adjustment) -> adjustment.
// Every camera of `obs` with frames needs K (solve.intrinsics by id). When OK, *synchronised is obs synchronised
// with the final offsets. Returns summary->IsOk(). Throws InputError only for inconsistent observations.
bool EstimatePerspectiveOffsets(const io::Observations& obs, const PerspectiveOffsetOptions& options,
                                const planar::PlanarPipelineOptions& solve,
                                PerspectiveOffsetSummary* summary, io::Observations* synchronised);

}  // namespace rigrecon::timesync
