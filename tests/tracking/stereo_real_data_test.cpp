// Stereo clouds and registration on the real stereo sets in ../shared/data (see its SOURCES.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <Eigen/Eigenvalues>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/calibration_formats.h"
#include "assets/calibration_io.h"
#include "assets/mesh_io.h"
#include "tracking/point_kdtree.h"
#include "tracking/registration_metrics.h"
#include "tracking/stereo_extrinsics.h"
#include "tracking/stereo_registration.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

fs::path Data(const std::string& relative) { return fs::path(TWINLABEL_SHARED_DATA_DIR) / relative; }

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

std::vector<double> Depths(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> z;
  for (const auto& p : points) z.push_back(p.z());
  return z;
}

// RMS distance (mm) of points (twin frame) to a densely sampled surface, over the points within max_mm, and the
// fraction of points within max_mm.
std::pair<double, double> RmsToSurface(const std::vector<Eigen::Vector3d>& points, const Point3Tree& surface,
                                       const Rigid3& surface_from_points, double max_mm) {
  const SurfaceFit fit = FitToSurface(points, surface, surface_from_points, max_mm);
  return {fit.rmse, fit.fitness};
}

// Distances of points to their least-squares plane (mm).
std::vector<double> PlaneResiduals(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d n = eig.eigenvectors().col(0);
  std::vector<double> r;
  for (const auto& p : points) r.push_back(std::abs(n.dot(p - mean)));
  return r;
}

TEST(StereoRealData, OpenCasCloudRegistersToTheCtSurface) {
  const fs::path root = Data("opencas-stereo-sd22");
  if (!fs::exists(root)) GTEST_SKIP() << "needs ../shared/data/opencas-stereo-sd22";
  const std::string stem = (root / "Stereo_SD_d_complete_22_").string();
  // The original calibration file keeps the rational model's 8 terms (the calib.* split keeps 5).
  auto calibration = LoadCalibration(stem + "Calibration.txt");
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  const cv::Mat left = cv::imread(stem + "IMG_left.bmp"), right = cv::imread(stem + "IMG_right.bmp");
  ASSERT_FALSE(left.empty() || right.empty());
  auto ct = LoadMesh(stem + "CT_cut.stl");
  ASSERT_TRUE(ct.ok()) << ct.status().message();
  PatientTwin twin;
  TwinStructure surface;
  surface.name = "ct_surface";
  surface.mesh = *ct;
  twin.structures.push_back(surface);
  // The CT surface is given in the left camera frame: the identity is the reference alignment and the start.
  auto r = RegisterStereo(left, right, *calibration, twin, Rigid3::Identity());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::vector<double> z = Depths(r->cloud.points);
  const std::vector<Eigen::Vector3d> samples = ct->SamplePoints(300000, 3);
  const Point3Tree dense(samples);
  const auto before = RmsToSurface(r->cloud.points, dense, Rigid3::Identity(), 5.0);
  const auto after = RmsToSurface(r->cloud.points, dense, r->icp.target_from_source, 5.0);
  std::printf("[ opencas ] %zu points (%d px in the mask), depth 1/50/99 %% %.1f / %.1f / %.1f mm; RMS to the CT "
              "surface %.2f mm before ICP (%.1f %% within 5 mm), %.2f mm after (%.1f %%); ICP moved %.2f mm, "
              "%.2f deg; %d iterations, %.0f ms\n",
              r->cloud.points.size(), r->mask_pixels, Quantile(z, 0.01), Quantile(z, 0.5), Quantile(z, 0.99),
              before.first, 100 * before.second, after.first, 100 * after.second,
              r->cam_from_twin.translation.norm(), RotationDistance(r->cam_from_twin, Rigid3::Identity()) * 180 / M_PI,
              r->icp.iterations, r->time_ms);
  EXPECT_GT(r->cloud.points.size(), 50000u);
  EXPECT_GT(Quantile(z, 0.5), 42.0);  // the CT surface spans z 42-64 mm
  EXPECT_LT(Quantile(z, 0.5), 64.0);
  // Measured: 0.83 mm before, 0.78 mm after, 99.5 % of the points within 5 mm.
  EXPECT_GT(after.second, 0.98);
  EXPECT_LT(after.first, 0.95);
  EXPECT_LE(after.first, before.first + 0.02);
  EXPECT_LT(r->cam_from_twin.translation.norm(), 3.0);
}

TEST(StereoRealData, HamlynHeartPhantomCloudInsideItsMask) {
  const fs::path root = Data("hamlyn-heart-phantom-f7");
  if (!fs::exists(root)) GTEST_SKIP() << "needs ../shared/data/hamlyn-heart-phantom-f7";
  auto calibration = LoadCalibration(root.string(), 360, 288);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  const cv::Mat left = cv::imread((root / "f7_dynamic_deint_L_0100.png").string());
  const cv::Mat right = cv::imread((root / "f7_dynamic_deint_R_0100.png").string());
  cv::Mat mask = cv::imread((root / "f7_dynamic_deint_mask_0100.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty() || mask.empty());
  StereoCloudOptions o;
  auto cloud = ComputeStereoCloud(left, right, *calibration, mask, o);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  const std::vector<double> z = Depths(cloud->points);
  std::printf("[ hamlyn ] %zu points of %d mask px (%d valid disparities, %d outliers removed), depth 1/50/99 %% "
              "%.1f / %.1f / %.1f mm, %d disparities searched, %.0f ms\n",
              cloud->points.size(), cv::countNonZero(mask), cloud->valid_disparities, cloud->removed_outliers,
              Quantile(z, 0.01), Quantile(z, 0.5), Quantile(z, 0.99), cloud->num_disparities, cloud->time_ms);
  const std::vector<double> plane = PlaneResiduals(cloud->points);
  std::printf("[ hamlyn ] distance to the best plane median %.2f mm, 90 %% %.2f mm\n", Quantile(plane, 0.5),
              Quantile(plane, 0.9));
  // A smooth patch of the phantom about 60 mm from the scope (measured 0.49 / 1.26 mm from its plane).
  EXPECT_GT(cloud->points.size(), 6000u);
  EXPECT_GT(Quantile(z, 0.5), 40.0);
  EXPECT_LT(Quantile(z, 0.5), 100.0);
  EXPECT_LT(Quantile(z, 0.99) - Quantile(z, 0.01), 10.0);
  EXPECT_LT(Quantile(plane, 0.5), 0.8);
  EXPECT_LT(Quantile(plane, 0.9), 2.0);
}

TEST(StereoRealData, VikingDotPlateIsAPlaneAtItsPnpDepth) {
  const fs::path root = Data("ucl-viking-stereo-dots");
  if (!fs::exists(root)) GTEST_SKIP() << "needs ../shared/data/ucl-viking-stereo-dots";
  // The set has both cameras' intrinsics but no extrinsics: estimate them from the plate's dot grid.
  auto calibration = LoadCalibration(root.string(), 1920, 1080);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  ASSERT_FALSE(calibration->IsStereo());
  auto K = ReadMatrixFile((root / "calib.right.intrinsics.txt").string());
  auto D = ReadMatrixFile((root / "calib.right.distortion.txt").string());
  ASSERT_TRUE(K.ok() && D.ok());
  const std::vector<double> dist(D->data(), D->data() + D->size());
  auto right_camera = CameraModel::FromK(Eigen::Matrix3d(*K), 1920, 1080, dist);
  ASSERT_TRUE(right_camera.ok()) << right_camera.status().message();
  const cv::Mat left = cv::imread((root / "snapshot_14_08_32/left_image.png").string());
  const cv::Mat right = cv::imread((root / "snapshot_14_08_32/right_image.png").string());
  ASSERT_FALSE(left.empty() || right.empty());
  auto extrinsics = EstimateStereoExtrinsics(left, right, calibration->left, *right_camera);
  ASSERT_TRUE(extrinsics.ok()) << extrinsics.status().message();
  calibration->right = *right_camera;
  calibration->right_from_left = extrinsics->right_from_left;
  const double baseline = extrinsics->right_from_left.translation.norm();

  // The plate inside the outer dots.
  std::vector<cv::Point> hull;
  std::vector<cv::Point> centres;
  for (const auto& c : extrinsics->left.centres) centres.emplace_back(cv::Point(cvRound(c.x), cvRound(c.y)));
  cv::convexHull(centres, hull);
  cv::Mat mask = cv::Mat::zeros(left.size(), CV_8U);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  // The dots repeat every ~50 px: search only the disparities of the plate's depth span (from the PnP pose, with a
  // margin), so that no second period of the grid fits.
  double z_near = 1e300, z_far = 0;
  for (int corner = 0; corner < 4; ++corner) {
    const Eigen::Vector3d p((corner % 2) * 15 * 4.0, (corner / 2) * 13 * 4.0, 0.0);
    const double depth = (extrinsics->left.cam_from_grid * p).z();
    z_near = std::min(z_near, depth);
    z_far = std::max(z_far, depth);
  }
  StereoCloudOptions o;
  o.stride = 2;
  ASSERT_TRUE(LimitToDepthSpan(*calibration, 0.8 * z_near, 1.25 * z_far, &o).ok());
  auto cloud = ComputeStereoCloud(left, right, *calibration, mask, o);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  ASSERT_GT(cloud->points.size(), 1000u);
  // Distances to the plate plane from the left camera's PnP pose (z = 0 in the grid frame).
  const Rigid3 grid_from_left = extrinsics->left.cam_from_grid.Inverse();
  std::vector<double> off_plane, z = Depths(cloud->points);
  for (const auto& p : cloud->points) off_plane.push_back((grid_from_left * p).z());
  std::vector<double> abs_off;
  for (double d : off_plane) abs_off.push_back(std::abs(d));
  std::printf("[ viking ] estimated baseline %.2f mm (PnP %.2f / %.2f px); %zu points, depth 1/50/99 %% %.1f / %.1f / "
              "%.1f mm; distance to the PnP plate plane median %.2f mm (signed %.2f), 90 %% %.2f mm; %.0f ms\n",
              baseline, extrinsics->left.rms_px, extrinsics->right.rms_px, cloud->points.size(), Quantile(z, 0.01),
              Quantile(z, 0.5), Quantile(z, 0.99), Quantile(abs_off, 0.5), Quantile(off_plane, 0.5),
              Quantile(abs_off, 0.9), cloud->time_ms);
  const std::vector<double> plane = PlaneResiduals(cloud->points);
  std::printf("[ viking ] distance to the best plane median %.2f mm, 90 %% %.2f mm\n", Quantile(plane, 0.5),
              Quantile(plane, 0.9));
  // A Viking 3D scope: a few mm of baseline, and a flat plate seen where PnP puts it (single-view extrinsics:
  // measured 1.66 mm median off the PnP plane, 0.98 mm off its own best plane at 2 mm per disparity pixel).
  EXPECT_GT(baseline, 3.0);
  EXPECT_LT(baseline, 6.0);
  EXPECT_LT(extrinsics->left.rms_px, 1.5);
  EXPECT_LT(extrinsics->right.rms_px, 1.5);
  EXPECT_GT(cloud->points.size(), 100000u);
  EXPECT_GT(Quantile(z, 0.01), 0.9 * z_near);
  EXPECT_LT(Quantile(z, 0.99), 1.1 * z_far);
  EXPECT_LT(Quantile(abs_off, 0.5), 2.5);
  EXPECT_LT(Quantile(plane, 0.5), 1.5);
  EXPECT_LT(Quantile(plane, 0.9), 4.0);
}

}  // namespace
}  // namespace twinlabel
