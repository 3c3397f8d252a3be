#include "assets/image_standardisation.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace twinlabel {
namespace {

CameraModel RealCamera() {
  Eigen::Matrix3d K;
  K << 820, 0, 641.3, 0, 815, 355.8, 0, 0, 1;
  return *CameraModel::FromK(K, 1280, 720, {-0.21, 0.08, 0.001, -0.0005, -0.01});
}

TEST(ImageStandardisation, WarpOfAProjectedPointLandsWhereKDefaultProjectsIt) {
  const CameraModel real = RealCamera();
  StandardisationOptions options;
  options.K_default = DefaultStandardIntrinsics(real, 224);
  auto s = FrameStandardiser::Create(real, options);
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-40, 40), z(120, 300);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
    const Eigen::Vector2d in_real = real.Project(p);  // distorted pixel of K_real
    const Eigen::Vector2d warped = s->MapPixel(in_real);
    const Eigen::Vector2d expected = s->output_camera().ProjectPinhole(p);
    EXPECT_LT((warped - expected).norm(), 1e-6) << i;
  }
}

TEST(ImageStandardisation, ImageContentMovesWithTheWarp) {
  const CameraModel real = RealCamera();
  StandardisationOptions options;
  options.K_default = DefaultStandardIntrinsics(real, 224);
  auto s = FrameStandardiser::Create(real, options);
  ASSERT_TRUE(s.ok());
  // A bright disc around the real projection of a point must appear around K_default's projection.
  const Eigen::Vector3d p(25, -15, 180);
  const Eigen::Vector2d in_real = real.Project(p);
  cv::Mat frame(720, 1280, CV_8UC1, cv::Scalar(0));
  cv::circle(frame, cv::Point2d(in_real.x(), in_real.y()), 18, cv::Scalar(255), cv::FILLED, cv::LINE_AA);
  auto out = s->Apply(frame);
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(out->cols, 224);
  const cv::Moments m = cv::moments(*out);
  ASSERT_GT(m.m00, 0);
  const Eigen::Vector2d centroid(m.m10 / m.m00, m.m01 / m.m00);
  EXPECT_LT((centroid - s->output_camera().ProjectPinhole(p)).norm(), 0.3);
}

TEST(ImageStandardisation, RejectsAFrameOfAnotherSize) {
  const CameraModel real = RealCamera();
  StandardisationOptions options;
  options.K_default = DefaultStandardIntrinsics(real, 64);
  options.size = 64;
  auto s = FrameStandardiser::Create(real, options);
  ASSERT_TRUE(s.ok());
  auto out = s->Apply(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)));
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("1280x720"), std::string::npos);
  options.size = 0;
  EXPECT_FALSE(FrameStandardiser::Create(real, options).ok());
}

}  // namespace
}  // namespace twinlabel
