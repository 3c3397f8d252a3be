#include "core/camera_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>

namespace twinlabel {
namespace {

// A realistic laparoscope-like camera: 1920x1080, f ~ 1000..2000 px, principal point near the centre.
CameraModel RandomCamera(std::mt19937& rng, int num_dist) {
  std::uniform_real_distribution<double> f(900.0, 2100.0), c(-60.0, 60.0), aspect(0.97, 1.03);
  std::uniform_real_distribution<double> k1(-0.35, 0.05), k2(-0.1, 0.25), p(-0.004, 0.004), k3(-0.15, 0.3);
  std::uniform_real_distribution<double> k456(-0.02, 0.02);
  std::vector<double> dist;
  if (num_dist >= 4) dist = {k1(rng), k2(rng), p(rng), p(rng)};
  if (num_dist >= 5) dist.push_back(k3(rng));
  if (num_dist == 8)
    for (int i = 0; i < 3; ++i) dist.push_back(k456(rng));
  const double fx = f(rng);
  Eigen::Matrix3d K;
  K << fx, 0, 959.5 + c(rng), 0, fx * aspect(rng), 539.5 + c(rng), 0, 0, 1;
  return *CameraModel::FromK(K, 1920, 1080, dist);
}

// Random points in front of the camera, inside a cone of half-angle ~27 degrees (|x/z|, |y/z| <= 0.5).
std::vector<Eigen::Vector3d> RandomPoints(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> xy(-0.5, 0.5), z(20.0, 400.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double depth = z(rng);
    points.emplace_back(xy(rng) * depth, xy(rng) * depth, depth);
  }
  return points;
}

cv::Mat CvK(const CameraModel& cam) {
  return (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
}

cv::Mat CvDist(const CameraModel& cam) {
  cv::Mat d(1, cam.num_dist, CV_64F);
  for (int i = 0; i < cam.num_dist; ++i) d.at<double>(i) = cam.dist[i];
  return d;
}

class CameraModelDistortion : public ::testing::TestWithParam<int> {};

TEST_P(CameraModelDistortion, ProjectMatchesOpenCvProjectPoints) {
  std::mt19937 rng(100 + GetParam());
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const CameraModel cam = RandomCamera(rng, GetParam());
    const auto points = RandomPoints(rng, 200);
    std::vector<cv::Point3d> cv_points;
    for (const auto& p : points) cv_points.emplace_back(p.x(), p.y(), p.z());
    std::vector<cv::Point2d> cv_pixels;
    cv::projectPoints(cv_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvK(cam), CvDist(cam), cv_pixels);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d px = cam.Project(points[i]);
      worst = std::max(worst, (px - Eigen::Vector2d(cv_pixels[i].x, cv_pixels[i].y)).norm());
    }
  }
  EXPECT_LT(worst, 1e-6) << "worst difference to cv::projectPoints in px";
}

TEST_P(CameraModelDistortion, UndistortInvertsDistort) {
  std::mt19937 rng(200 + GetParam());
  std::uniform_real_distribution<double> xy(-0.5, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    const CameraModel cam = RandomCamera(rng, GetParam());
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector2d x(xy(rng), xy(rng));
      EXPECT_LT((cam.Undistort(cam.Distort(x)) - x).norm(), 1e-10) << x.transpose();
    }
  }
}

TEST_P(CameraModelDistortion, UnprojectThenProjectReturnsThePixel) {
  std::mt19937 rng(300 + GetParam());
  std::uniform_real_distribution<double> depth(10.0, 300.0);
  for (int trial = 0; trial < 10; ++trial) {
    const CameraModel cam = RandomCamera(rng, GetParam());
    // Pixels of the distorted image: the projections of points inside the cone.
    for (const auto& p : RandomPoints(rng, 100)) {
      const Eigen::Vector2d pixel = cam.Project(p);
      const double z = depth(rng);
      const Eigen::Vector3d q = cam.Unproject(pixel, z);
      EXPECT_NEAR(q.z(), z, 1e-12);
      EXPECT_LT((cam.Project(q) - pixel).norm(), 1e-7);
      // The ray through the pixel passes through the original point.
      EXPECT_LT((cam.UnprojectRay(pixel) * p.z() - p).norm(), 1e-7 * p.z());
    }
  }
}

TEST_P(CameraModelDistortion, UndistortPixelMatchesOpenCvUndistortPoints) {
  std::mt19937 rng(400 + GetParam());
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const CameraModel cam = RandomCamera(rng, GetParam());
    std::vector<cv::Point2d> distorted;
    std::vector<Eigen::Vector2d> ours;
    for (const auto& p : RandomPoints(rng, 100)) {
      const Eigen::Vector2d pixel = cam.Project(p);
      distorted.emplace_back(pixel.x(), pixel.y());
      ours.push_back(cam.UndistortPixel(pixel));
      // Exact answer: the pinhole projection of the same point.
      EXPECT_LT((ours.back() - cam.ProjectPinhole(p)).norm(), 1e-7);
    }
    std::vector<cv::Point2d> undistorted;
    // OpenCV's default stops after 5 iterations; ask for convergence to compare like with like.
    cv::undistortPoints(distorted, undistorted, CvK(cam), CvDist(cam), cv::noArray(), CvK(cam),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
    for (size_t i = 0; i < ours.size(); ++i)
      worst = std::max(worst, (ours[i] - Eigen::Vector2d(undistorted[i].x, undistorted[i].y)).norm());
  }
  EXPECT_LT(worst, 1e-4) << "worst difference to cv::undistortPoints in px";
}

INSTANTIATE_TEST_SUITE_P(FourFiveEight, CameraModelDistortion, ::testing::Values(4, 5, 8));

TEST(CameraModel, StrongLaparoscopeDistortionRoundTripsOverTheImage) {
  // The Open-CAS laparoscope (k1 -0.74, k2 2.93, k3 -3.85) on a 20 px grid of its 720x576 image. Its radial model
  // peaks at a distorted radius of 0.625 (normalised), so the far corners have no pre-image and must give NaN;
  // every other pixel must round-trip.
  Eigen::Matrix3d K;
  K << 439.1244812012, 0, 329.4085998535, 0, 468.6556701660, 308.6358642578, 0, 0, 1;
  const CameraModel cam =
      *CameraModel::FromK(K, 720, 576, {-0.7391278148, 2.9319500923, -0.0009275854, -0.0061899871, -3.8506040573});
  double worst = 0.0;
  int valid = 0, invalid = 0;
  for (int v = 0; v < 576; v += 20)
    for (int u = 0; u < 720; u += 20) {
      const Eigen::Vector2d pixel(u, v);
      const double r_distorted = Eigen::Vector2d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy).norm();
      const Eigen::Vector3d ray = cam.UnprojectRay(pixel);
      if (r_distorted < 0.6) {
        ASSERT_TRUE(ray.allFinite()) << u << " " << v;
      }
      if (r_distorted > 0.64) {
        EXPECT_TRUE(ray.hasNaN()) << u << " " << v;
      }
      if (ray.allFinite()) {
        ++valid;
        worst = std::max(worst, (cam.Project(ray) - pixel).norm());
      } else {
        ++invalid;
      }
    }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(valid, 500) << invalid;
  EXPECT_GT(invalid, 100) << valid;
}

TEST(CameraModel, PointsBehindTheCameraGiveNaN) {
  Eigen::Matrix3d K;
  K << 500, 0, 4.5, 0, 500, 4.5, 0, 0, 1;
  const CameraModel cam = *CameraModel::FromK(K, 10, 10, {-0.2, 0.05, 0, 0, 0});
  EXPECT_TRUE(cam.Project(Eigen::Vector3d(0, 0, -1)).hasNaN());
  EXPECT_TRUE(cam.Project(Eigen::Vector3d(1, 0, 0)).hasNaN());
  EXPECT_TRUE(cam.ProjectPinhole(Eigen::Vector3d(0, 0, -5)).hasNaN());
}

TEST(CameraModel, ScaledCameraProjectsToTheResizedPixel) {
  std::mt19937 rng(7);
  for (const int n : {0, 5, 8}) {
    const CameraModel cam = RandomCamera(rng, n);
    for (const auto& [sx, sy] : {std::pair{0.5, 0.5}, std::pair{1.0 / 3.0, 0.25}, std::pair{2.0, 1.0}}) {
      const CameraModel scaled = cam.Scaled(sx, sy);
      EXPECT_EQ(scaled.width, std::lround(cam.width * sx));
      EXPECT_EQ(scaled.height, std::lround(cam.height * sy));
      for (const auto& p : RandomPoints(rng, 50)) {
        // Pixel centres at integers: the image edge at -0.5 is where resizing is anchored (as cv::resize does).
        const Eigen::Vector2d px = cam.Project(p);
        const Eigen::Vector2d expected((px.x() + 0.5) * sx - 0.5, (px.y() + 0.5) * sy - 0.5);
        EXPECT_LT((scaled.Project(p) - expected).norm(), 1e-9);
      }
    }
    // Scaling by s then 1/s gives back the camera.
    const CameraModel back = cam.Scaled(0.5, 0.5).Scaled(2.0, 2.0);
    EXPECT_NEAR(back.cx, cam.cx, 1e-12);
    EXPECT_NEAR(back.fy, cam.fy, 1e-12);
  }
}

TEST(CameraModel, CroppedCameraProjectsToTheShiftedPixel) {
  std::mt19937 rng(8);
  const CameraModel cam = RandomCamera(rng, 5);
  const CameraModel crop = cam.Cropped(240, 30, 1440, 1020);
  EXPECT_EQ(crop.width, 1440);
  EXPECT_EQ(crop.height, 1020);
  for (const auto& p : RandomPoints(rng, 100)) {
    const Eigen::Vector2d expected = cam.Project(p) - Eigen::Vector2d(240, 30);
    EXPECT_LT((crop.Project(p) - expected).norm(), 1e-9);
    EXPECT_LT((crop.UnprojectRay(expected) - cam.UnprojectRay(expected + Eigen::Vector2d(240, 30))).norm(), 1e-12);
  }
}

TEST(CameraModel, WithoutDistortionKeepsK) {
  std::mt19937 rng(9);
  const CameraModel cam = RandomCamera(rng, 8);
  EXPECT_TRUE(cam.HasDistortion());
  const CameraModel pinhole = cam.WithoutDistortion();
  EXPECT_FALSE(pinhole.HasDistortion());
  EXPECT_TRUE(pinhole.K().isApprox(cam.K()));
  const Eigen::Vector3d p(12, -7, 90);
  EXPECT_LT((pinhole.Project(p) - cam.ProjectPinhole(p)).norm(), 1e-12);
}

TEST(CameraModel, StandardisationWarpMapsRealPixelsToDefaultPixels) {
  std::mt19937 rng(10);
  Eigen::Matrix3d K_default;
  K_default << 1000, 0, 319.5, 0, 1000, 255.5, 0, 0, 1;  // the kidney study's default camera, 640x512
  const CameraModel cam_default = *CameraModel::FromK(K_default, 640, 512);
  for (int trial = 0; trial < 10; ++trial) {
    const CameraModel real = RandomCamera(rng, 0);
    const Eigen::Matrix3d A = StandardisationWarp(K_default, real.K());
    // A is affine (last row 0 0 1): a plain 2D warp of the undistorted image.
    EXPECT_NEAR(A(2, 0), 0.0, 1e-15);
    EXPECT_NEAR(A(2, 1), 0.0, 1e-15);
    EXPECT_NEAR(A(2, 2), 1.0, 1e-15);
    for (const auto& p : RandomPoints(rng, 50)) {
      const Eigen::Vector2d u = real.ProjectPinhole(p);
      const Eigen::Vector3d warped = A * u.homogeneous();
      EXPECT_LT((warped.hnormalized() - cam_default.ProjectPinhole(p)).norm(), 1e-8);
    }
  }
  EXPECT_TRUE(StandardisationWarp(K_default, K_default).isIdentity(1e-12));
}

TEST(CameraModel, FromKAndValidateRejectBadInput) {
  Eigen::Matrix3d K;
  K << 800, 0, 320, 0, 800, 240, 0, 0, 1;
  EXPECT_TRUE(CameraModel::FromK(K, 640, 480).ok());
  EXPECT_TRUE(CameraModel::FromK(K, 640, 480, {0.1, 0.01, 0, 0}).ok());
  const auto five = CameraModel::FromK(K, 640, 480, {0.1, 0.01, 0.001, 0.002, 0.003});
  ASSERT_TRUE(five.ok());
  EXPECT_EQ(five->num_dist, 5);
  EXPECT_EQ(five->Distortion().size(), 5u);
  EXPECT_DOUBLE_EQ(five->Distortion()[4], 0.003);

  const auto three = CameraModel::FromK(K, 640, 480, {0.1, 0.2, 0.3});
  ASSERT_FALSE(three.ok());
  EXPECT_NE(three.status().message().find("3"), std::string::npos);
  EXPECT_FALSE(CameraModel::FromK(K, 640, 480, std::vector<double>(14, 0.0)).ok());
  EXPECT_FALSE(CameraModel::FromK(K, 0, 480).ok());
  EXPECT_FALSE(CameraModel::FromK(K, 640, -1).ok());
  Eigen::Matrix3d skew = K;
  skew(0, 1) = 2.0;
  EXPECT_FALSE(CameraModel::FromK(skew, 640, 480).ok());
  Eigen::Matrix3d negative = K;
  negative(1, 1) = -800;
  EXPECT_FALSE(CameraModel::FromK(negative, 640, 480).ok());
  Eigen::Matrix3d nan = K;
  nan(0, 2) = std::nan("");
  EXPECT_FALSE(CameraModel::FromK(nan, 640, 480).ok());
  EXPECT_FALSE(CameraModel::FromK(K, 640, 480, {0.1, std::nan(""), 0, 0, 0}).ok());

  CameraModel cam = *CameraModel::FromK(K, 640, 480);
  EXPECT_TRUE(cam.Validate().ok());
  cam.num_dist = 6;
  EXPECT_FALSE(cam.Validate().ok());
  cam.num_dist = 0;
  cam.fx = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(cam.Validate().ok());
}

TEST(CameraModel, FromKRejectsAProjectiveLastRow) {
  Eigen::Matrix3d K;
  K << 800, 0, 320, 0, 800, 240, 0.001, 0, 1;
  EXPECT_FALSE(CameraModel::FromK(K, 640, 480).ok());
  K << 800, 0, 320, 0, 800, 240, 0, 0, 2;
  EXPECT_FALSE(CameraModel::FromK(K, 640, 480).ok());
}

}  // namespace
}  // namespace twinlabel
