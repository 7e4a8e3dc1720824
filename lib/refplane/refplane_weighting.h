// Corners through a lens model into the reference-plane solver: undistortion with lib/camera and the pixel
// covariance propagated into the rows of S and into the bundle adjustment (docs/math.md §B.13).
//
//   raw pixel uv (distorted, camera's pixels)  --Unproject-->  xy (normalised undistorted)
//   undistorted pixel  x = K_lens xy  (2-vector, K_lens = the lens's fx, fy, cx, cy: a pinhole of the same K)
//   A = d x / d uv = diag(fx, fy) J_xy_uv                                        (2x2, J from Unproject)
//   Sigma_x = sigma_c^2 A A^T                                                    (2x2, sigma_c: the camera's noise)
//   W = (sigma_0 / sigma_c) (A A^T)^(-1/2)          so  W Sigma_x W^T = sigma_0^2 I
// The solver multiplies the two re-weighted rows of each observation by W (View::whitening); the refinement fits
// the raw pixels through the lens (View::lens, View::distorted_points), so it is maximum likelihood in pixels.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "camera/camera_model.h"
#include "io/observations.h"
#include "refplane/refplane_solver.h"

namespace rigrecon::refplane {

struct LensWeightingOptions {
  double pixel_sigma = 1.0;                   // sigma_0 and every camera's sigma_c (px per coordinate)
  std::map<std::string, double> camera_sigma; // sigma_c per camera id (overrides pixel_sigma for that camera)
  bool whiten = true;                         // false: undistort only, every row of S weighted alike
  void Check() const;                         // throws InputError
};

struct LensWeightingSummary {
  int num_observations = 0;       // observations of the views with a lens model
  int num_undistorted = 0;
  std::vector<std::string> dropped;  // "camera/utime/id: outside_valid_region" for corners that cannot be undistorted
  double max_noise_gain = 1;      // max over observations of the largest singular value of A (1: pinhole)
};

// Views in undistorted pixels with whitening, lens and distorted_points set, for every view whose camera has a
// model in `lenses` with a distortion or a K (a view without one passes through with W = sigma_0/sigma_c I).
// View::K is set to K_lens when not given. Never throws (a corner that cannot be undistorted is dropped and
// listed); options must have passed Check().
std::vector<View> UndistortViews(const std::vector<View>& views, const std::map<std::string, camera::CameraModel>& lenses,
                                 const LensWeightingOptions& options, LensWeightingSummary* summary = nullptr);

// The lens models of the cameras in `obs` that carry a distortion model (and so a K): camera id -> model. Cameras
// without distortion are left out (their pixels are already undistorted; UndistortViews passes them through).
std::map<std::string, camera::CameraModel> LensesFromObservations(const io::Observations& obs);

// RMS (px) of `result` against the raw pixels: for views with a lens, |lens(K_lens^-1 x_est) - uv| over
// distorted_points; otherwise the undistorted residual. Non-reference observations unless include_reference
// (the refinement's objective in pixels, §B.13). 0 when nothing is explained.
double RawPixelRms(const RefPlaneResult& result, const std::vector<View>& views, bool include_reference = false);

// Per camera id: the noise sigma_c (px per coordinate) estimated from a refined result's raw-pixel residuals,
// sqrt(sum |r|^2 / (2 N_c)) times sqrt(2N / (2N - p)) with p the free parameters (3(n+m) - 4 of the linear
// model, first order); feed it back as LensWeightingOptions::camera_sigma.
std::map<std::string, double> EstimateCameraSigma(const RefPlaneResult& result, const std::vector<View>& views);

}  // namespace rigrecon::refplane
