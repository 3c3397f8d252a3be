#include "assets/video_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

using testing::TempDir;

// A smooth synthetic frame that changes with `t`: gradients plus a moving disc and a rectangle.
cv::Mat SyntheticFrame(int width, int height, int t) {
  cv::Mat frame(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      frame.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>((x * 255) / width),
                                            static_cast<uint8_t>((y * 255) / height),
                                            static_cast<uint8_t>(128 + 100 * std::sin(0.03 * (x + y) + 0.2 * t)));
    }
  }
  cv::circle(frame, cv::Point(20 + 3 * t, height / 2), 18, cv::Scalar(30, 200, 240), cv::FILLED, cv::LINE_AA);
  cv::rectangle(frame, cv::Rect(width - 60, 10 + t, 40, 30), cv::Scalar(250, 250, 250), cv::FILLED);
  return frame;
}

TEST(VideoWriterTest, RejectsOddSizeAndBadOptions) {
  TempDir dir("writer");
  EXPECT_FALSE(VideoWriter::Open(dir.File("odd.mp4"), 321, 240).ok());
  VideoWriterOptions bad;
  bad.fps = 0.0;
  EXPECT_FALSE(VideoWriter::Open(dir.File("bad.mp4"), 320, 240, bad).ok());
}

TEST(VideoWriterTest, RejectsWrongFrameSize) {
  TempDir dir("writer");
  auto writer = VideoWriter::Open(dir.File("a.mp4"), 320, 240);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  EXPECT_FALSE((*writer)->Write(cv::Mat(100, 100, CV_8UC3, cv::Scalar(0))).ok());
  EXPECT_FALSE((*writer)->Write(cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))).ok());
  EXPECT_TRUE((*writer)->Close().ok());
}

TEST(VideoWriterTest, Writes60FramesThatFfmpegDecodesWithHighPsnr) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  TempDir dir("writer");
  const int width = 320, height = 240, count = 60;
  VideoWriterOptions options;
  options.fps = 30.0;
  options.gop = 12;
  options.max_b_frames = 2;
  const std::string path = dir.File("synthetic.mp4");
  {
    auto writer = VideoWriter::Open(path, width, height, options);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int t = 0; t < count; ++t) ASSERT_TRUE((*writer)->Write(SyntheticFrame(width, height, t)).ok());
    ASSERT_TRUE((*writer)->Close().ok());
  }
  ASSERT_GT(std::filesystem::file_size(path), 1000u);
  const std::vector<cv::Mat> decoded = testing::DecodeWithFfmpegCli(path, width, height);
  ASSERT_EQ(decoded.size(), size_t(count));
  for (int t = 0; t < count; ++t) {
    const double psnr = cv::PSNR(SyntheticFrame(width, height, t), decoded[t]);
    EXPECT_GT(psnr, 35.0) << "frame " << t;
  }
}

TEST(VideoWriterTest, DestructorFinishesTheFile) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  TempDir dir("writer");
  const std::string path = dir.File("unclosed.mp4");
  {
    auto writer = VideoWriter::Open(path, 64, 48);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int t = 0; t < 10; ++t) ASSERT_TRUE((*writer)->Write(SyntheticFrame(64, 48, t)).ok());
  }
  EXPECT_EQ(testing::DecodeWithFfmpegCli(path, 64, 48).size(), 10u);
}

}  // namespace
}  // namespace twinlabel
