#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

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

}  // namespace
