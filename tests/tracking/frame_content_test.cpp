// tracking/frame_content: the figures of a frame without a pose, and the reduced copy a video scan measures once.
#include "tracking/frame_content.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace twinlabel {
namespace {

// Tissue-like test image: blobs of a few tens of pixels over a shading gradient, seeded.
cv::Mat Textured(int width, int height, int seed) {
  cv::Mat img(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double v = 120 + 50 * std::sin(0.21 * x + seed) * std::cos(0.17 * y - seed) + 30.0 * x / width;
      img.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(v));
    }
  return img;
}

TEST(FrameContent, ReducedCopyGivesTheSameFiguresAsTheFullFrame) {
  const cv::Mat a = Textured(640, 512, 1), b = Textured(640, 512, 2);
  const cv::Mat ra = ReduceForFrameContent(a), rb = ReduceForFrameContent(b);
  EXPECT_EQ(ra.cols, 160);
  EXPECT_EQ(ra.rows, 128);
  EXPECT_EQ(ra.type(), CV_8UC1);
  const FrameContent full = MeasureFrameContent(a), reduced = MeasureFrameContent(ra);
  EXPECT_DOUBLE_EQ(full.mean, reduced.mean);
  EXPECT_DOUBLE_EQ(full.sharpness, reduced.sharpness);
  EXPECT_DOUBLE_EQ(full.contrast, reduced.contrast);
  EXPECT_DOUBLE_EQ(FrameDifference(a, b), FrameDifference(ra, rb));
  EXPECT_DOUBLE_EQ(FrameDifference(ra, ra.clone()), 0.0);
}

TEST(FrameContent, BlackBlankAndContentFramesAndWhatBlurAndHazeDoToTheFigures) {
  const cv::Mat content = Textured(320, 256, 3);
  cv::Mat black(256, 320, CV_8UC3, cv::Scalar::all(4)), grey(256, 320, CV_8UC3, cv::Scalar::all(128));
  EXPECT_EQ(ClassifyFrameContent(MeasureFrameContent(black)), FrameContentClass::kBlack);
  EXPECT_EQ(ClassifyFrameContent(MeasureFrameContent(grey)), FrameContentClass::kBlank);
  const FrameContent c = MeasureFrameContent(content);
  EXPECT_EQ(ClassifyFrameContent(c), FrameContentClass::kContent);
  cv::Mat blurred, hazy;
  cv::GaussianBlur(content, blurred, cv::Size(0, 0), 6.0);
  content.convertTo(hazy, -1, 0.25, 140);
  const FrameContent b = MeasureFrameContent(blurred), h = MeasureFrameContent(hazy);
  EXPECT_LT(b.sharpness, 0.35 * c.sharpness);  // the anomaly check's blur rule
  EXPECT_LT(h.contrast, 0.55 * c.contrast);    // and its smoke rule
  EXPECT_LT(h.sharpness, 0.6 * c.sharpness);
  EXPECT_THROW(ReduceForFrameContent(cv::Mat()), std::invalid_argument);
}

}  // namespace
}  // namespace twinlabel
