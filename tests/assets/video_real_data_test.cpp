#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "assets/video_source.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

struct RealVideo {
  const char* relative_path;
  int64_t frames;
  const char* codec;
  int width, height;
};

// Frame counts from ../shared/data/SOURCES.md (ffprobe -count_frames).
const RealVideo kRealVideos[] = {
    {"lap-video-rvim/endo.mp4", 250, "h264", 1280, 720},
    {"ucl-lap-chessboard/video/left.ogv", 10, "theora", 1920, 1080},
    {"sks-aruco-tracking-video/multipattern.avi", 10, "mpeg4", 640, 480},
    {"sks-aruco-tracking-video/output.avi", 10, "mjpeg", 640, 480},
};

class RealVideoTest : public ::testing::TestWithParam<RealVideo> {};

TEST_P(RealVideoTest, CountsMatchAndRandomAccessEqualsSequentialDecode) {
  const RealVideo& v = GetParam();
  const std::string path = std::string(TWINLABEL_SHARED_DATA_DIR) + "/" + v.relative_path;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared test data not present: " << path;
  testing::TempDir dir("real-video");
  VideoOpenOptions options;
  options.index_cache_path = dir.File("index");  // the shared data folder is read-only
  auto source = VideoSource::Open(path, options);
  ASSERT_TRUE(source.ok()) << source.status().message();
  const VideoInfo& info = (*source)->info();
  EXPECT_EQ(info.frame_count, v.frames);
  EXPECT_EQ(info.codec, v.codec);
  EXPECT_EQ(info.width, v.width);
  EXPECT_EQ(info.height, v.height);
  EXPECT_TRUE(info.damage.empty()) << info.damage;

  std::vector<uint64_t> hashes;
  std::vector<cv::Mat> reference;
  if (testing::HaveFfmpeg() && v.frames <= 10) reference = testing::DecodeWithFfmpegCli(path, v.width, v.height);
  for (int64_t i = 0; i < info.frame_count; ++i) {
    auto frame = (*source)->Frame(i);
    ASSERT_TRUE(frame.ok()) << "frame " << i << ": " << frame.status().message();
    hashes.push_back(testing::HashImage(*frame));
    if (!reference.empty()) {
      ASSERT_EQ(reference.size(), size_t(v.frames));
      EXPECT_LE(testing::MaxAbsDiff(*frame, reference[i]), 3.0) << "frame " << i;
    }
  }

  options.cache_bytes = 1;  // no caching: every access seeks
  auto random = VideoSource::Open(path, options);
  ASSERT_TRUE(random.ok()) << random.status().message();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int64_t> pick(0, info.frame_count - 1);
  const int count = info.frame_count > 50 ? 60 : 20;
  for (int k = 0; k < count; ++k) {
    const int64_t i = pick(rng);
    auto frame = (*random)->Frame(i);
    ASSERT_TRUE(frame.ok()) << "frame " << i << ": " << frame.status().message();
    EXPECT_EQ(testing::HashImage(*frame), hashes[i]) << v.relative_path << " frame " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealVideoTest, ::testing::ValuesIn(kRealVideos),
                         [](const ::testing::TestParamInfo<RealVideo>& info) {
                           std::string name = std::filesystem::path(info.param.relative_path).stem().string();
                           return name + "_" + info.param.codec;
                         });

// endo.mp4: spot-check against an independent decode of the first frames.
TEST(RealVideoTest, EndoFirstFramesMatchFfmpeg) {
  const std::string path = std::string(TWINLABEL_SHARED_DATA_DIR) + "/lap-video-rvim/endo.mp4";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared test data not present: " << path;
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  const std::vector<cv::Mat> reference = testing::DecodeWithFfmpegCli(path, 1280, 720, 102);
  ASSERT_EQ(reference.size(), 102u);
  testing::TempDir dir("real-video");
  VideoOpenOptions options;
  options.index_cache_path = dir.File("index");
  auto source = VideoSource::Open(path, options);
  ASSERT_TRUE(source.ok()) << source.status().message();
  for (int64_t i : {0, 1, 2, 50, 99, 100, 101}) {
    auto frame = (*source)->Frame(i);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_LE(testing::MaxAbsDiff(*frame, reference[i]), 3.0) << "frame " << i;
  }
}

}  // namespace
}  // namespace twinlabel
