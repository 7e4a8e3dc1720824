// CameraModel against OpenCV (cv::projectPoints, cv::fisheye::projectPoints, cv::undistortPoints,
// cv::fisheye::undistortPoints): projection, Jacobians and undistortion agree to 1e-9 px on random points within
// the field of view, for 60–120° lenses with realistic coefficients. Fixed seeds.
#include "camera/camera_model.h"

#include <cmath>
#include <random>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace rigrecon::camera {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Lens {
  const char* name;
  DistortionModel model;
  std::vector<double> coeffs;
  double hfov_deg;  // horizontal field of view of a 640×480 image
};

std::vector<Lens> Lenses() {
  return {
      {"none_90", DistortionModel::kNone, {}, 90},
      {"radtan4_70", DistortionModel::kRadTan, {-0.28, 0.08, 4e-4, -3e-4}, 70},
      {"radtan5_90", DistortionModel::kRadTan, {-0.30, 0.10, 1e-3, -5e-4, -0.02}, 90},
      {"radtan5_60", DistortionModel::kRadTan, {-0.12, 0.03, -2e-4, 6e-4, 0.0}, 60},
      {"rational8_110", DistortionModel::kRadTan, {-0.30, 0.08, 5e-4, 2e-4, 0.01, 0.05, 0.01, 0.001}, 110},
      {"equi_100", DistortionModel::kEquidistant, {-0.01, 0.05, -0.07, 0.03}, 100},
      {"equi_120", DistortionModel::kEquidistant, {0.02, -0.01, 0.004, -0.001}, 120},
  };
}

// A 640×480 camera whose undistorted horizontal half-angle is hfov/2 at the image edge (approximately: the
// focal length is chosen for the undistorted pinhole, so strongly distorted lenses see a bit more).
CameraModel MakeCamera(const Lens& lens) {
  CameraModel cam;
  cam.image_size = {640, 480};
  const double f = 320.0 / std::tan(0.5 * lens.hfov_deg * kPi / 180.0);
  cam.K = {f, f * 1.002, 321.3, 238.7};
  cam.distortion.model = lens.model;
  cam.distortion.coeffs = lens.coeffs;
  return cam;
}

cv::Mat CvK(const CameraModel& cam) {
  return (cv::Mat_<double>(3, 3) << cam.K[0], 0, cam.K[2], 0, cam.K[1], cam.K[3], 0, 0, 1);
}

cv::Mat CvD(const CameraModel& cam) {
  if (cam.distortion.coeffs.empty()) return cv::Mat::zeros(1, 4, CV_64F);
  return cv::Mat(cam.distortion.coeffs, true).reshape(1, 1);
}

// Random camera-frame points within the diagonal field of view (a cone of half-angle atan(r_max)), depth 0.3–5.
std::vector<cv::Point3d> RandomPoints(const CameraModel& cam, int n, std::mt19937* rng) {
  const double r_img = std::hypot(320.0 / cam.K[0], 240.0 / cam.K[1]);
  const double r_max = std::min(r_img, 0.98 * cam.MaxValidRadius());
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < n; ++i) {
    const double r = r_max * std::sqrt(uni(*rng));
    const double phi = 2 * kPi * uni(*rng);
    const double z = 0.3 + 4.7 * uni(*rng);
    points.emplace_back(r * std::cos(phi) * z, r * std::sin(phi) * z, z);
  }
  return points;
}

class CameraModelVsOpenCv : public ::testing::TestWithParam<Lens> {};

TEST_P(CameraModelVsOpenCv, ProjectionAndJacobianMatchOpenCv) {
  const CameraModel cam = MakeCamera(GetParam());
  ASSERT_EQ(cam.Validate(), "");
  std::mt19937 rng(11);
  const std::vector<cv::Point3d> points = RandomPoints(cam, 500, &rng);
  std::vector<cv::Point2d> cv_uv;
  cv::Mat jac;
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  int t_col = 3;  // columns of d(u, v) / d(tvec) = d(u, v) / d(X_c) when rvec = tvec = 0
  if (cam.distortion.model == DistortionModel::kEquidistant) {
    cv::fisheye::projectPoints(points, cv_uv, zero, zero, CvK(cam), CvD(cam), 0.0, jac);
    t_col = 11;  // fisheye layout: f(2), c(2), k(4), om(3), T(3), alpha(1)
  } else {
    cv::projectPoints(points, zero, zero, CvK(cam), CvD(cam), cv_uv, jac);
  }
  double max_err = 0, max_jerr = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Matrix<double, 2, 3> J;
    const Eigen::Vector2d uv = cam.Project({points[i].x, points[i].y, points[i].z}, &J);
    max_err = std::max(max_err, (uv - Eigen::Vector2d(cv_uv[i].x, cv_uv[i].y)).norm());
    EXPECT_LT((uv - cam.Project({points[i].x, points[i].y, points[i].z})).norm(), 1e-12);
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 3; ++c) {
        max_jerr = std::max(max_jerr, std::abs(J(r, c) - jac.at<double>(2 * i + r, t_col + c)));
      }
    }
  }
  EXPECT_LT(max_err, 1e-9) << GetParam().name;
  EXPECT_LT(max_jerr, 1e-9) << GetParam().name << " (px per unit depth)";
}

TEST_P(CameraModelVsOpenCv, UnprojectInvertsOpenCvProjectionAndMatchesUndistortPoints) {
  const CameraModel cam = MakeCamera(GetParam());
  std::mt19937 rng(12);
  const std::vector<cv::Point3d> points = RandomPoints(cam, 500, &rng);
  std::vector<cv::Point2d> cv_uv, cv_xy;
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  // OpenCV's iterations (a fixed point for radtan, Newton in θ for fisheye) stop at `criteria`; fisheye marks
  // points whose iteration did not reach EPS as (-1e6, -1e6), hence 1e-14 rather than 0.
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 2000, 1e-14);
  if (cam.distortion.model == DistortionModel::kEquidistant) {
    cv::fisheye::projectPoints(points, cv_uv, zero, zero, CvK(cam), CvD(cam));
    cv::fisheye::undistortPoints(cv_uv, cv_xy, CvK(cam), CvD(cam), cv::noArray(), cv::noArray(), criteria);
  } else {
    cv::projectPoints(points, zero, zero, CvK(cam), CvD(cam), cv_uv);
    cv::undistortPoints(cv_uv, cv_xy, CvK(cam), CvD(cam), cv::noArray(), cv::noArray(), criteria);
  }
  double max_truth = 0, max_cv = 0, max_jerr = 0;
  int cv_converged = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Matrix2d J_xy_uv;
    const UnprojectResult res = cam.Unproject({cv_uv[i].x, cv_uv[i].y}, &J_xy_uv);
    ASSERT_TRUE(res.ok()) << GetParam().name << " point " << i << ": " << UnprojectStatusName(res.status);
    const Eigen::Vector2d truth(points[i].x / points[i].z, points[i].y / points[i].z);
    // Errors in pixels: normalised differences times the focal length.
    max_truth = std::max(max_truth, cam.K[0] * (res.xy - truth).norm());
    // Compared where OpenCV's own answer is one (its fixed point does not converge near the edge of strongly
    // distorted lenses: there it stops at 2000 iterations somewhere else).
    const Eigen::Vector2d xy_cv(cv_xy[i].x, cv_xy[i].y);
    if ((cam.ProjectNormalised(xy_cv) - Eigen::Vector2d(cv_uv[i].x, cv_uv[i].y)).norm() < 1e-10) {
      ++cv_converged;
      max_cv = std::max(max_cv, cam.K[0] * (res.xy - xy_cv).norm());
    }
    Eigen::Matrix2d J_uv_xy;
    cam.ProjectNormalised(res.xy, &J_uv_xy);
    max_jerr = std::max(max_jerr, (J_xy_uv * J_uv_xy - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_truth, 1e-9) << GetParam().name;
  EXPECT_LT(max_cv, 1e-9) << GetParam().name;
  EXPECT_GE(cv_converged, 300) << GetParam().name << ": OpenCV converged on too few points to compare";
  EXPECT_LT(max_jerr, 1e-12) << GetParam().name;
}

INSTANTIATE_TEST_SUITE_P(Lenses, CameraModelVsOpenCv, ::testing::ValuesIn(Lenses()),
                         [](const ::testing::TestParamInfo<Lens>& info) { return info.param.name; });

// The templates work with ceres::Jet (as Ceres autodiff uses them) and give Project's Jacobian, also at the
// optical axis (where the equidistant model's r = |xy| is not differentiable: the Taylor branch).
TEST(CameraModel, TemplatesAutodiffLikeCeres) {
  using Jet = ceres::Jet<double, 3>;
  for (const Lens& lens : Lenses()) {
    const CameraModel cam = MakeCamera(lens);
    for (const Eigen::Vector3d& X : {Eigen::Vector3d(0.3, -0.2, 1.1), Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(1e-9, 0, 1)}) {
      const Jet X_c[3] = {Jet(X[0], 0), Jet(X[1], 1), Jet(X[2], 2)};
      Jet uv[2];
      ProjectToPixel(cam, X_c, uv);
      Eigen::Matrix<double, 2, 3> J;
      const Eigen::Vector2d expected = cam.Project(X, &J);
      EXPECT_NEAR(uv[0].a, expected[0], 1e-10) << lens.name;
      EXPECT_NEAR(uv[1].a, expected[1], 1e-10) << lens.name;
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(uv[0].v[c], J(0, c), 1e-9) << lens.name;
        EXPECT_NEAR(uv[1].v[c], J(1, c), 1e-9) << lens.name;
        EXPECT_TRUE(std::isfinite(uv[0].v[c]) && std::isfinite(uv[1].v[c])) << lens.name;
      }
    }
  }
}

// Barrel distortion k1 = -0.3 alone folds back at r = 1/sqrt(3 * 0.3) = 1.054 (d(r (1 + k1 r²))/dr = 0):
// pixels beyond the fold's image have no inverse on the valid branch and are reported, not answered.
TEST(CameraModel, ReportsPixelsOutsideTheInvertibleRegion) {
  CameraModel cam;
  cam.image_size = {640, 480};
  cam.K = {200, 200, 320, 240};
  cam.distortion = {DistortionModel::kRadTan, {-0.3, 0, 0, 0}};
  const double r_fold = 1.0 / std::sqrt(0.9);
  EXPECT_NEAR(cam.MaxValidRadius(), r_fold, 1e-12);
  const double rd_fold = r_fold * (1 - 0.3 * r_fold * r_fold);  // largest distorted radius: 0.702
  // Just inside: inverted, and on the valid branch.
  UnprojectResult in = cam.Unproject({320 + 200 * 0.999 * rd_fold, 240});
  ASSERT_TRUE(in.ok()) << UnprojectStatusName(in.status);
  EXPECT_LT(in.xy.norm(), r_fold);
  EXPECT_NEAR(cam.ProjectNormalised(in.xy)[0], 320 + 200 * 0.999 * rd_fold, 1e-9);
  // Beyond: no undistorted point maps there.
  EXPECT_EQ(cam.Unproject({320 + 200 * 1.01 * rd_fold, 240}).status, UnprojectStatus::kOutsideValidRegion);
  EXPECT_EQ(cam.Unproject({320 + 200 * 1.01 * rd_fold * 0.6, 240 + 200 * 1.01 * rd_fold * 0.8}).status,
            UnprojectStatus::kOutsideValidRegion);
  EXPECT_EQ(cam.Unproject({std::nan(""), 240}).status, UnprojectStatus::kNonFinite);
  // The principal point and no distortion at all.
  EXPECT_EQ(cam.Unproject({320, 240}).xy, Eigen::Vector2d::Zero());
  CameraModel pinhole = cam;
  pinhole.distortion = {};
  EXPECT_TRUE(std::isinf(pinhole.MaxValidRadius()));
  EXPECT_NEAR((pinhole.Unproject({1000, -50}).xy - Eigen::Vector2d(3.4, -1.45)).norm(), 0, 1e-15);
}

// Equidistant: θ_d(θ) = θ (1 + k1 θ²) with k1 = -0.2 folds at θ = 1/sqrt(0.6) = 1.29 rad (74°).
TEST(CameraModel, EquidistantValidRegionIsAnAngle) {
  CameraModel cam;
  cam.K = {200, 200, 320, 240};
  cam.distortion = {DistortionModel::kEquidistant, {-0.2, 0, 0, 0}};
  EXPECT_NEAR(std::atan(cam.MaxValidRadius()), 1.0 / std::sqrt(0.6), 1e-9);
  cam.distortion.coeffs = {0.0, 0, 0, 0};
  EXPECT_NEAR(std::atan(cam.MaxValidRadius()), 89.0 * kPi / 180.0, 1e-12);  // the 89° cap
  // A ray 80° off axis (beyond any pinhole camera) is still undistorted exactly.
  const double theta = 80.0 * kPi / 180.0;
  const UnprojectResult r = cam.Unproject({320 + 200 * theta, 240});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(std::atan(r.xy.norm()), theta, 1e-12);
}

TEST(CameraModel, ValidateNamesTheProblem) {
  CameraModel cam;
  EXPECT_EQ(cam.Validate(), "");
  cam.distortion = {DistortionModel::kRadTan, {0.1, 0.2, 0.0}};
  EXPECT_EQ(cam.Validate(), "distortion: radtan takes 4, 5 or 8 coefficients, not 3");
  cam.distortion = {DistortionModel::kEquidistant, {0.1, 0.2, 0.0, std::nan("")}};
  EXPECT_EQ(cam.Validate(), "distortion: coefficients must be finite");
  cam.distortion = {};
  cam.K[1] = 0;
  EXPECT_EQ(cam.Validate(), "K: fx and fy must be positive and finite");
  DistortionModel m;
  EXPECT_TRUE(ParseDistortionModel("equidistant", &m));
  EXPECT_EQ(m, DistortionModel::kEquidistant);
  EXPECT_FALSE(ParseDistortionModel("fisheye", &m));
}

}  // namespace
}  // namespace rigrecon::camera
