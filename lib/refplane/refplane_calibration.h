// Metric mode from vanishing points for a whole set of views (Rother & Carlsson Secs 3.3-3.4, docs/math.md §B.7):
// per view K (zero skew, square pixels) and R_camera_world from the images of the world x, y, z directions,
//  - with intrinsics declared constant: ONE K for all views, the joint least-squares estimate over all views'
//    orthogonality constraints v_a^T w v_b = 0 (w = K^-T K^-1, 3 per view, 4 unknowns), then each R_j re-derived
//    with that K;
//  - with the sign ambiguity of R resolved without a hint: the vanishing points give the columns of R only up to
//    sign; det R = +1 leaves 4 choices per view (24 if the axis labels are unknown too; here they are given).
//    Relative to an already resolved view (the first, then the one sharing most points), each view's choice
//    is decided by a two-view metric solve per choice: admissible when the reconstructed points are in front of
//    both cameras (positive depth, cheirality), and among the admissible the one with the lowest reprojection
//    RMS (measured: of the 4 choices, typically 2 fail cheirality, and one wrong choice is in front as well but
//    its rays are inconsistent, RMS 30-80 px noise-free). The final choice is checked by a full solve.
//    The common choice of all views (R_j -> R_j D, D = diag(+-1) with det D = +1) is a rotation of the world
//    frame by 180 deg about an axis, a gauge no image measurement fixes: the first view's choice is the one of
//    its signed vanishing points (ChooseSigns in refplane_geometry.cc), or its hint.
//
// Why the joint LS and not the average of the per-view (f, u0, v0): per view the 3 constraints determine the 4
// homogeneous unknowns exactly, so each view's K carries all of its noise, and f = sqrt(w33/w11 - u0^2 - v0^2)
// of a view whose vanishing points are nearly at infinity (an axis nearly parallel to the image plane) is
// ill-conditioned; an average weights such views like the others. Stacking all 3m constraints weights each
// constraint equally (rows from unit vanishing points in one common image scaling), so a badly conditioned
// view contributes little in the directions it does not determine. Measured in refplane_calibration_test.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/check.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

// Homogeneous images of the world x, y and z directions in one view (any sign, any scale).
struct VanishingPoints {
  Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
};

enum class IntrinsicsMode {
  kPerView,         // K_j from view j's own vanishing points
  kConstantJoint,   // one K: joint LS over all views' constraints (default when constant; see header)
  kConstantAverage, // one K: mean of the per-view f, u0, v0 (for comparison)
};

struct VanishingCalibrationOptions {
  IntrinsicsMode intrinsics = IntrinsicsMode::kPerView;
  // Optional per view: R_camera_world close to the truth; when given for a view, its sign choice is the proper
  // choice closest to it and the cheirality search is skipped for that view. Empty, or one per view.
  std::vector<std::optional<Eigen::Matrix3d>> R_hints;
  // false: the three vanishing points of a view are orthogonal directions in unknown order (which is x, y, z
  // is not known), so R = base Q over all 24 proper signed permutations Q instead of the 4 sign choices
  // (Sec 3.4's 24-fold ambiguity); the same search (hint or cheirality + RMS) decides, and the world gauge
  // becomes a common signed permutation of the axes.
  bool axis_labels_known = true;
  // Cheirality: a sign choice is accepted when at least this fraction of the observations used in the solve
  // have positive depth in their view (noise can put a point seen at a grazing angle slightly behind).
  double min_front_fraction = 0.95;
  // Options of the metric solves used by the cheirality search and the final check (metric is forced on).
  // Default: no near-plane search (in metric mode the "reference plane" is the plane at infinity; the search
  // costs up to 10 solves per candidate and its exclusion decision is not needed to judge the depths).
  RefPlaneOptions solve = [] {
    RefPlaneOptions o;
    o.near_plane = NearPlaneMode::kNone;
    return o;
  }();
  void Check() const;  // throws rigrecon::InputError
};

enum class CalibrationStatus {
  kOk = 0,
  kBadInput,          // vanishing points count differs from the views, or a hint count mismatch
  kDegenerate,        // no real focal length (f^2 <= 0) from the constraints, or non-finite values
  kNotInFront,        // no sign choice puts the points in front of the cameras (or the metric solve failed)
};
const char* CalibrationStatusName(CalibrationStatus status);

struct VanishingCalibration {
  CalibrationStatus status = CalibrationStatus::kDegenerate;
  std::string message;
  bool ok() const { return status == CalibrationStatus::kOk; }
  std::vector<Eigen::Matrix3d> K;               // per view (all equal in the constant modes)
  std::vector<Eigen::Matrix3d> R_camera_world;  // per view, det +1
  std::vector<double> focal_px_per_view;        // each view's own estimate (0 where it had none)
  std::vector<int> sign_choice;                 // per view: index into the proper signed permutations Q
                                                // (R = base Q): 0-3 the sign choices {(+,+,+), (-,-,+), (-,+,-),
                                                // (+,-,-)}, 4-23 the ones that also permute the axes
  double front_fraction = 0;                    // of the final metric solve
  // RMS reprojection error (px) of the final metric solve. Check it: a view whose points are ALL behind it
  // (mirrored image) passes the cheirality test with a sign choice whose rays are inconsistent (measured: OK,
  // all in front, 49 px RMS noise-free); only points on both sides of a camera give kNotInFront.
  double rms_px = 0;
  // The views with K and R_camera_world filled in (ready for RefPlaneOptions::metric).
  std::vector<View> views;
};

// views: observations (reference points are ordinary points in metric mode); vps: one per view. Never throws.
VanishingCalibration CalibrateViewsFromVanishingPoints(const std::vector<View>& views,
                                                       const std::vector<VanishingPoints>& vps,
                                                       const std::array<std::string, 4>& reference,
                                                       const VanishingCalibrationOptions& options = {});

// The joint LS intrinsics (zero skew, square pixels) from the vanishing points of several views of one camera;
// nullopt when degenerate (f^2 <= 0 or non-finite).
std::optional<Eigen::Matrix3d> JointIntrinsicsFromVanishingPoints(const std::vector<VanishingPoints>& vps);

// Fraction of the observations of `views` (the ones `result` reconstructs as finite points) that lie in front of
// their camera: (R_j (X - C_j))_3 > 0 with R_j = K_j^-1 P_j's left block up to a positive scale (metric result).
double FrontFraction(const RefPlaneResult& result, const std::vector<View>& views);

}  // namespace rigrecon::refplane
