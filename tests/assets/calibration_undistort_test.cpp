// Undistortion and rectification maps: cache behaviour, geometry, and the scikit-surgeryimage known answers
// (reference images made with OpenCV 4.1.1.26, compared with TM_CCOEFF_NORMED >= 0.995 as the source test does).
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/calibration_io.h"
#include "assets/undistort_maps.h"

namespace twinlabel {
namespace {

namespace fs = std::filesystem;

fs::path Data(const std::string& relative) { return fs::path(TWINLABEL_SHARED_DATA_DIR) / relative; }

double Ncc(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat result;
  cv::matchTemplate(a, b, result, cv::TM_CCOEFF_NORMED);
  return result.at<float>(0, 0);
}

Calibration SmallStereo() {
  Eigen::Matrix3d K;
  K << 400, 0, 159.5, 0, 400, 119.5, 0, 0, 1;
  Calibration c;
  c.left = *CameraModel::FromK(K, 320, 240, {-0.3, 0.1, 0.001, -0.001, 0.0});
  c.right = *CameraModel::FromK(K, 320, 240, {-0.28, 0.09, 0.0, 0.0, 0.0});
  c.right_from_left = Rigid3(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                             Eigen::Vector3d(-5.0, 0.05, 0.1));
  return c;
}

TEST(UndistortMaps, ComputedOncePerCameraAndReused) {
  ClearRemapCache();
  const Calibration c = SmallStereo();
  const int before = RemapMapsComputed();
  const auto a = UndistortMaps(c.left);
  const auto b = UndistortMaps(c.left);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(RemapMapsComputed(), before + 1);
  const auto other = UndistortMaps(*c.right);
  EXPECT_NE(other.get(), a.get());
  EXPECT_EQ(RemapMapsComputed(), before + 2);
  EXPECT_EQ(a->size, cv::Size(320, 240));
  EXPECT_FALSE(a->output.HasDistortion());
  auto r1 = StereoRectify(c);
  auto r2 = StereoRectify(c);
  ASSERT_TRUE(r1.ok() && r2.ok());
  EXPECT_EQ(r1->get(), r2->get());
  EXPECT_EQ(RemapMapsComputed(), before + 4);
  StereoRectifyOptions taller;
  taller.output_height = 480;
  auto r3 = StereoRectify(c, taller);
  ASSERT_TRUE(r3.ok());
  EXPECT_NE(r3->get(), r1->get());
  EXPECT_EQ((*r3)->left->size, cv::Size(320, 480));
}

TEST(UndistortMaps, UndistortedImagePutsPointsAtTheirPinholePixel) {
  // Draw a dot where the distorted camera sees a point; after undistortion it must be at the pinhole pixel.
  const CameraModel cam = SmallStereo().left;
  const Eigen::Vector3d p(-30, 22, 100);
  const Eigen::Vector2d distorted = cam.Project(p), pinhole = cam.ProjectPinhole(p);
  ASSERT_GT((distorted - pinhole).norm(), 3.0);  // the test means something
  cv::Mat image(240, 320, CV_32F, cv::Scalar(0));
  cv::circle(image, cv::Point2d(distorted.x(), distorted.y()), 0, cv::Scalar(1.0), -1);
  cv::GaussianBlur(image, image, cv::Size(9, 9), 1.5);
  auto undistorted = UndistortImage(image, cam);
  ASSERT_TRUE(undistorted.ok());
  cv::Point peak;
  cv::minMaxLoc(*undistorted, nullptr, nullptr, nullptr, &peak);
  EXPECT_LT((Eigen::Vector2d(peak.x, peak.y) - pinhole).norm(), 1.01);
  // Wrong image size is an error, not a crash.
  EXPECT_FALSE(UndistortImage(cv::Mat(100, 100, CV_8UC3), cam).ok());
}

TEST(UndistortMaps, RectifiedCamerasShareRowsAndBaseline) {
  const Calibration c = SmallStereo();
  auto rect = StereoRectify(c);
  ASSERT_TRUE(rect.ok()) << rect.status().message();
  const StereoRectification& r = **rect;
  EXPECT_NEAR(r.baseline_mm, c.right_from_left->translation.norm(), 1e-12);
  // P2(0,3) = Tx * f with |Tx| the baseline.
  EXPECT_NEAR(std::abs(r.P2.at<double>(0, 3) / r.P2.at<double>(0, 0)), r.baseline_mm, 1e-9);
  // A 3D point lands on the same row in both rectified images.
  Eigen::Matrix3d R1, R2;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      R1(i, j) = r.R1.at<double>(i, j);
      R2(i, j) = r.R2.at<double>(i, j);
    }
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(10, -5, 80), Eigen::Vector3d(-20, 15, 150)}) {
    const Eigen::Vector3d pl = R1 * p;
    const Eigen::Vector3d pr = R2 * (*c.right_from_left * p);
    const double vl = r.P1.at<double>(1, 1) * pl.y() / pl.z() + r.P1.at<double>(1, 2);
    const double vr = r.P2.at<double>(1, 1) * pr.y() / pr.z() + r.P2.at<double>(1, 2);
    EXPECT_NEAR(vl, vr, 1e-9);
  }
  Calibration mono;
  mono.left = c.left;
  EXPECT_FALSE(StereoRectify(mono).ok());
}

// The scikit-surgeryimage test passed the calib.r2l.* files to cv2.stereoRectify as (R, T), i.e. as
// right_from_left, although by scikit-surgery's naming (and by the row alignment of these images: 0.19 px with our
// reading against 0.63 px) r2l is left_from_right. To reproduce its reference images we do the same.
Calibration AsScikitSurgeryImageUsedIt(Calibration c) {
  c.right_from_left = c.right_from_left->Inverse();
  return c;
}

TEST(UndistortMaps, OpenCvSampleMatchesScikitSurgeryImageReference) {
  const fs::path root = Data("sksimage-stereo-rectify-gt/opencv-left01-right01");
  if (!fs::exists(root)) GTEST_SKIP() << "shared test data not found: " << root;
  auto calibration = LoadCalibration(root.string(), 640, 480);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  const cv::Mat left = cv::imread((root / "left01.jpg").string(), cv::IMREAD_COLOR);
  const cv::Mat right = cv::imread((root / "right01.jpg").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(left.empty() || right.empty());
  auto ul = UndistortImage(left, calibration->left);
  auto ur = UndistortImage(right, *calibration->right);
  ASSERT_TRUE(ul.ok() && ur.ok());
  const double ncc_ul = Ncc(*ul, cv::imread((root / "left_cv_undistorted_4.1.1.26.png").string()));
  const double ncc_ur = Ncc(*ur, cv::imread((root / "right_cv_undistorted_4.1.1.26.png").string()));
  StereoRectifyOptions options;  // alpha 0, zero disparity, same size: as the source test
  auto rectified = RectifyPair(left, right, AsScikitSurgeryImageUsedIt(*calibration), options);
  ASSERT_TRUE(rectified.ok()) << rectified.status().message();
  const double ncc_rl = Ncc(rectified->first, cv::imread((root / "left_cv_rectified_4.1.1.26.png").string()));
  const double ncc_rr = Ncc(rectified->second, cv::imread((root / "right_cv_rectified_4.1.1.26.png").string()));
  std::printf("[ opencv-left01-right01 ] NCC undistorted %.5f %.5f, rectified %.5f %.5f\n", ncc_ul, ncc_ur, ncc_rl,
              ncc_rr);
  EXPECT_GE(ncc_ul, 0.995);
  EXPECT_GE(ncc_ur, 0.995);
  EXPECT_GE(ncc_rl, 0.995);
  EXPECT_GE(ncc_rr, 0.995);
}

TEST(UndistortMaps, InterlacedFieldWithDoubleHeightRectification) {
  const fs::path root = Data("sksimage-stereo-rectify-gt/ucl-interlaced-chessboard");
  if (!fs::exists(root)) GTEST_SKIP() << "shared test data not found: " << root;
  // Intrinsics are in field coordinates: each field is 1920x540.
  auto calibration = LoadCalibration(root.string(), 1920, 540);
  ASSERT_TRUE(calibration.ok()) << calibration.status().message();
  const cv::Mat left = cv::imread((root / "leftImage.png").string(), cv::IMREAD_COLOR);
  const cv::Mat right = cv::imread((root / "rightImage.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(left.size(), cv::Size(1920, 540));
  auto ul = UndistortImage(left, calibration->left);
  auto ur = UndistortImage(right, *calibration->right);
  ASSERT_TRUE(ul.ok() && ur.ok());
  const double ncc_ul = Ncc(*ul, cv::imread((root / "left_ucl_undistorted_4.1.1.26.png").string()));
  const double ncc_ur = Ncc(*ur, cv::imread((root / "right_ucl_undistorted_4.1.1.26.png").string()));
  StereoRectifyOptions options;
  options.output_width = 1920;
  options.output_height = 1080;  // the source test rectifies each field into a full-height frame
  auto rectified = RectifyPair(left, right, AsScikitSurgeryImageUsedIt(*calibration), options);
  ASSERT_TRUE(rectified.ok()) << rectified.status().message();
  ASSERT_EQ(rectified->first.size(), cv::Size(1920, 1080));
  const double ncc_rl = Ncc(rectified->first, cv::imread((root / "left_ucl_rectified_4.1.1.26.png").string()));
  const double ncc_rr = Ncc(rectified->second, cv::imread((root / "right_ucl_rectified_4.1.1.26.png").string()));
  std::printf("[ ucl-interlaced ] NCC undistorted %.5f %.5f, rectified %.5f %.5f\n", ncc_ul, ncc_ur, ncc_rl, ncc_rr);
  EXPECT_GE(ncc_ul, 0.995);
  EXPECT_GE(ncc_ur, 0.995);
  EXPECT_GE(ncc_rl, 0.995);
  EXPECT_GE(ncc_rr, 0.995);
}

}  // namespace
}  // namespace twinlabel
