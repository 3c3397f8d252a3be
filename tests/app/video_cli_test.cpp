#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <sys/wait.h>

#include "assets/video_source.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun RunCli(const std::string& args) {
  const std::string cmd = std::string(TWINLABEL_EXE) + " " + args + " 2>/dev/null";
  CliRun run;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

class VideoCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / "twinlabel_video_cli";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    video_ = (dir_ / "v.mp4").string();
    if (std::system(("ffmpeg -nostdin -y -v error -f lavfi -i testsrc2=size=160x120:rate=25:duration=6 -c:v libx264 "
                     "-preset ultrafast -g 50 -sc_threshold 0 -bf 2 " + video_ + " >/dev/null 2>&1").c_str()) != 0) {
      video_.clear();
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string video_;
};

TEST_F(VideoCliTest, InfoJsonDescribesTheVideo) {
  if (video_.empty()) GTEST_SKIP() << "ffmpeg CLI cannot make the test video";
  const CliRun run = RunCli("info " + video_ + " --json");
  ASSERT_EQ(run.code, 0);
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
  const std::string png = (dir_ / "f.png").string();
  ASSERT_EQ(RunCli("frame " + video_ + " --index 77 --out " + png).code, 0);
  const cv::Mat written = cv::imread(png, cv::IMREAD_COLOR);
  auto source = twinlabel::VideoSource::Open(video_);
  ASSERT_TRUE(source.ok());
  auto frame = (*source)->Frame(77);
  ASSERT_TRUE(frame.ok());
  ASSERT_EQ(written.size(), frame->size());
  EXPECT_EQ(cv::norm(written, *frame, cv::NORM_INF), 0.0);
  EXPECT_EQ(RunCli("frame " + video_ + " --index 150 --out " + png).code, 1);  // out of range
  EXPECT_EQ(RunCli("frame " + video_ + " --out " + png).code, 2);              // --index missing
  EXPECT_EQ(RunCli("frame " + (dir_ / "missing.mp4").string() + " --index 0 --out " + png).code, 1);
}

}  // namespace
