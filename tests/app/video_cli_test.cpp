#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "assets/calibration_io.h"
#include "assets/video_source.h"
#include "tests/app/cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using twinlabel::testing::CliResult;

class VideoCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::make_unique<twinlabel::testing::TestDir>("video_cli");
    video_ = dir_->File("v.mp4");
    if (std::system(("ffmpeg -nostdin -y -v error -f lavfi -i testsrc2=size=160x120:rate=25:duration=6 -c:v libx264 "
                     "-preset ultrafast -g 50 -sc_threshold 0 -bf 2 " + video_ + " >/dev/null 2>&1").c_str()) != 0) {
      video_.clear();
    }
  }
  CliResult RunCli(const std::string& args) const { return twinlabel::testing::RunTwinlabel(args, dir_->path()); }
  std::unique_ptr<twinlabel::testing::TestDir> dir_;
  std::string video_;
};

TEST_F(VideoCliTest, InfoJsonDescribesTheVideo) {
  if (video_.empty()) GTEST_SKIP() << "ffmpeg CLI cannot make the test video";
  const CliResult run = RunCli("info " + video_ + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json doc = nlohmann::json::parse(run.out);
  EXPECT_EQ(doc["frames"], 150);
  EXPECT_NEAR(doc["fps"].get<double>(), 25.0, 1e-6);
  EXPECT_EQ(doc["width"], 160);
  EXPECT_EQ(doc["height"], 120);
  EXPECT_EQ(doc["codec"], "h264");
  EXPECT_EQ(doc["gop"], 50);
  EXPECT_EQ(doc["keyframes"], 3);
  EXPECT_EQ(doc["vfr"], false);
}

TEST_F(VideoCliTest, FrameWritesTheExactFrame) {
  if (video_.empty()) GTEST_SKIP() << "ffmpeg CLI cannot make the test video";
  const std::string png = dir_->File("f.png");
  const CliResult written_run = RunCli("frame " + video_ + " --index 77 --out " + png);
  ASSERT_EQ(written_run.code, 0) << written_run.err;
  const cv::Mat written = cv::imread(png, cv::IMREAD_COLOR);
  auto source = twinlabel::VideoSource::Open(video_);
  ASSERT_TRUE(source.ok());
  auto frame = (*source)->Frame(77);
  ASSERT_TRUE(frame.ok());
  ASSERT_EQ(written.size(), frame->size());
  EXPECT_EQ(cv::norm(written, *frame, cv::NORM_INF), 0.0);
  EXPECT_EQ(RunCli("frame " + video_ + " --index 150 --out " + png).code, 1);  // out of range
  EXPECT_EQ(RunCli("frame " + video_ + " --out " + png).code, 2);              // --index missing
  EXPECT_EQ(RunCli("frame " + dir_->File("missing.mp4") + " --index 0 --out " + png).code, 1);
}

TEST_F(VideoCliTest, FrameUndistortsWithTheCalibrationLikeOpenCv) {
  if (video_.empty()) GTEST_SKIP() << "ffmpeg CLI cannot make the test video";
  Eigen::Matrix3d K;
  K << 150, 0, 79.5, 0, 152, 59.5, 0, 0, 1;
  const std::vector<double> dist = {-0.3, 0.1, 0.002, -0.001, 0.0};
  twinlabel::Calibration calibration;
  calibration.left = twinlabel::CameraModel::FromK(K, 160, 120, dist).value();
  const std::string calib = dir_->File("calib.yaml");
  ASSERT_TRUE(twinlabel::SaveCalibration(calib, calibration).ok());
  const std::string png = dir_->File("u.png");
  const CliResult run = RunCli("frame " + video_ + " --index 40 --out " + png + " --calib " + calib + " --undistort");
  ASSERT_EQ(run.code, 0) << run.err;
  const cv::Mat written = cv::imread(png, cv::IMREAD_COLOR);
  auto source = twinlabel::VideoSource::Open(video_);
  ASSERT_TRUE(source.ok());
  auto frame = (*source)->Frame(40);
  ASSERT_TRUE(frame.ok());
  cv::Mat cvK(3, 3, CV_64F), expected;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cvK.at<double>(r, c) = K(r, c);
  cv::undistort(*frame, expected, cvK, dist);
  ASSERT_EQ(written.size(), expected.size());
  cv::Mat diff;
  cv::absdiff(written, expected, diff);
  double worst = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
  EXPECT_LE(worst, 1.0) << "differs from cv::undistort";
  EXPECT_GT(cv::norm(written, *frame, cv::NORM_L1), 0.0) << "the frame was not changed";

  EXPECT_EQ(RunCli("frame " + video_ + " --index 40 --out " + png + " --undistort").code, 2);  // needs --calib
  twinlabel::Calibration other = calibration;
  other.left = twinlabel::CameraModel::FromK(K, 320, 240, dist).value();
  const std::string wrong = dir_->File("calib_320.yaml");
  ASSERT_TRUE(twinlabel::SaveCalibration(wrong, other).ok());
  const CliResult mismatch = RunCli("frame " + video_ + " --index 40 --out " + png + " --calib " + wrong + " --undistort");
  EXPECT_EQ(mismatch.code, 1);
  EXPECT_NE(mismatch.err.find("320x240"), std::string::npos) << mismatch.err;
}

}  // namespace
