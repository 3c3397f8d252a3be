// The region of interest drawn for the stereo cloud (session/roi_drawing.h): closing rules, the filled mask, and the
// pinhole -> raw pixel conversion used when the view is undistorted.
#include "session/roi_drawing.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace twinlabel {
namespace {

TEST(RoiDrawing, ClosesOnTheFirstVertexOrOnRequestAndFillsTheMask) {
  RoiState roi;
  AddRoiVertex(roi, {10, 10}, 5);  // not drawing: ignored
  EXPECT_TRUE(roi.vertices.empty());
  BeginRoi(roi, 3);
  AddRoiVertex(roi, {100, 50}, 5);
  AddRoiVertex(roi, {300, 50}, 5);
  EXPECT_FALSE(CloseRoi(roi));  // two vertices: not a region
  EXPECT_TRUE(roi.drawing);
  AddRoiVertex(roi, {101, 51}, 5);  // near the first, but only two vertices yet: a vertex
  EXPECT_EQ(roi.vertices.size(), 3u);
  UndoRoiVertex(roi);
  AddRoiVertex(roi, {300, 250}, 5);
  AddRoiVertex(roi, {100, 250}, 5);
  AddRoiVertex(roi, {102, 48}, 5);  // on the first vertex: closes
  EXPECT_TRUE(roi.closed);
  EXPECT_FALSE(roi.drawing);
  ASSERT_EQ(roi.vertices.size(), 4u);
  EXPECT_TRUE(RoiApplies(roi, 3));
  EXPECT_FALSE(RoiApplies(roi, 4));  // another sequence
  EXPECT_DOUBLE_EQ(RoiAreaPx(roi), 200.0 * 200.0);

  const cv::Mat mask = RoiMask(roi, 640, 480);
  ASSERT_EQ(mask.type(), CV_8UC1);
  ASSERT_EQ(mask.size(), cv::Size(640, 480));
  EXPECT_NEAR(cv::countNonZero(mask), 201 * 201, 2 * 201);  // pixel centres on the edges count
  EXPECT_EQ(mask.at<uint8_t>(150, 200), 255);
  EXPECT_EQ(mask.at<uint8_t>(40, 200), 0);
  EXPECT_EQ(mask.at<uint8_t>(150, 320), 0);

  roi.use = false;
  EXPECT_FALSE(RoiApplies(roi, 3));
  ClearRoi(roi);
  EXPECT_TRUE(RoiMask(roi, 640, 480).empty());
  EXPECT_EQ(RoiAreaPx(roi), 0.0);
}

TEST(RoiDrawing, PinholePixelsGoBackToTheRawPixelsTheyCameFrom) {
  Eigen::Matrix3d K;
  K << 800, 0, 330, 0, 790, 250, 0, 0, 1;
  auto cam = CameraModel::FromK(K, 640, 480, {-0.3, 0.12, 0.001, -0.002, 0});
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  for (const Eigen::Vector2d raw : {Eigen::Vector2d(20, 30), Eigen::Vector2d(40, 440), Eigen::Vector2d(600, 450)}) {
    const Eigen::Vector2d pinhole = cam->UndistortPixel(raw);
    EXPECT_GT((pinhole - raw).norm(), 0.5);  // the lens does move these corner pixels
    EXPECT_LT((RawFromPinholePixel(*cam, pinhole) - raw).norm(), 1e-6);
  }
  auto plain = CameraModel::FromK(K, 640, 480);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(RawFromPinholePixel(*plain, Eigen::Vector2d(12.5, 7)), Eigen::Vector2d(12.5, 7));
}

}  // namespace
}  // namespace twinlabel
