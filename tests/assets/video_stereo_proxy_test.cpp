#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/stereo_frames.h"
#include "assets/video_proxy.h"
#include "assets/video_source.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

// A view with a unique value per (view, frame, row) so any row mix-up shows.
cv::Mat View(int width, int height, int view, int frame) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    image.row(y).setTo(cv::Scalar(view * 100 + frame, y % 256, (3 * y + 7 * view) % 256));
  return image;
}

TEST(StereoFramesTest, SplitsEveryPackedLayoutExactly) {
  const cv::Mat left = View(40, 30, 0, 1), right = View(40, 30, 1, 1);
  cv::Mat sbs, tb, interlaced(60, 40, CV_8UC3);
  cv::hconcat(left, right, sbs);
  cv::vconcat(left, right, tb);
  for (int r = 0; r < 30; ++r) {
    left.row(r).copyTo(interlaced.row(2 * r));
    right.row(r).copyTo(interlaced.row(2 * r + 1));
  }
  for (auto [packed, layout] : {std::pair{sbs, StereoLayout::kSideBySide}, std::pair{tb, StereoLayout::kTopBottom},
                                std::pair{interlaced, StereoLayout::kRowInterlaced}}) {
    auto pair = SplitStereoFrame(packed, layout);
    ASSERT_TRUE(pair.ok()) << pair.status().message();
    EXPECT_EQ(cv::norm(pair->left, left, cv::NORM_INF), 0.0) << StereoLayoutName(layout);
    EXPECT_EQ(cv::norm(pair->right, right, cv::NORM_INF), 0.0) << StereoLayoutName(layout);
  }
  auto swapped = SplitStereoFrame(interlaced, StereoLayout::kRowInterlaced, /*left_on_odd_rows=*/true);
  ASSERT_TRUE(swapped.ok());
  EXPECT_EQ(cv::norm(swapped->left, right, cv::NORM_INF), 0.0);
  EXPECT_FALSE(SplitStereoFrame(cv::Mat(31, 40, CV_8UC3), StereoLayout::kRowInterlaced).ok());
  EXPECT_FALSE(ParseStereoLayout("diagonal").ok());
  EXPECT_EQ(*ParseStereoLayout("interlaced"), StereoLayout::kRowInterlaced);
}

TEST(StereoFramesTest, OpensPackedAndTwoFileSources) {
  testing::TempDir dir("stereo");
  std::filesystem::create_directories(dir.path() / "sbs");
  std::filesystem::create_directories(dir.path() / "left");
  std::filesystem::create_directories(dir.path() / "right");
  for (int f = 0; f < 4; ++f) {
    cv::Mat packed;
    cv::hconcat(View(32, 24, 0, f), View(32, 24, 1, f), packed);
    cv::imwrite((dir.path() / "sbs" / ("f" + std::to_string(f) + ".png")).string(), packed);
    cv::imwrite((dir.path() / "left" / ("f" + std::to_string(f) + ".png")).string(), View(32, 24, 0, f));
    cv::imwrite((dir.path() / "right" / ("f" + std::to_string(f) + ".png")).string(), View(32, 24, 1, f));
  }
  StereoFramesOptions options;
  options.layout = StereoLayout::kSideBySide;
  auto sbs = StereoFrames::Open((dir.path() / "sbs").string(), "", options);
  ASSERT_TRUE(sbs.ok()) << sbs.status().message();
  EXPECT_EQ((*sbs)->width(), 32);
  EXPECT_EQ((*sbs)->height(), 24);
  EXPECT_EQ((*sbs)->frame_count(), 4);
  options.layout = StereoLayout::kTwoFiles;
  auto two = StereoFrames::Open((dir.path() / "left").string(), (dir.path() / "right").string(), options);
  ASSERT_TRUE(two.ok()) << two.status().message();
  for (int f : {3, 0, 2}) {
    auto a = (*sbs)->Frame(f);
    auto b = (*two)->Frame(f);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(cv::norm(a->left, View(32, 24, 0, f), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a->right, View(32, 24, 1, f), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(b->left, a->left, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(b->right, a->right, cv::NORM_INF), 0.0);
  }
  EXPECT_FALSE((*two)->Frame(4).ok());
  EXPECT_FALSE(StereoFrames::Open((dir.path() / "left").string(), "", options).ok());  // right file missing
}

TEST(ScrubProxyTest, AllIntraProxyHasTheSameFramesAtLowResolution) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("proxy");
  const std::string video = dir.File("v.mp4");
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=640x480:rate=25:duration=3",
                                 "-c:v libx264 -preset ultrafast -g 50 -bf 2", video));
  std::atomic<double> progress{0.0};
  ScrubProxyOptions options;
  options.max_side = 160;
  options.progress = &progress;
  const std::string proxy_path = ScrubProxyPath(video);
  auto result = BuildScrubProxy(video, proxy_path, options);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_EQ(result->frames_written, 75);
  EXPECT_EQ(result->width, 160);
  EXPECT_EQ(result->height, 120);
  EXPECT_DOUBLE_EQ(progress.load(), 1.0);
  // In the cache folder, not beside the video; complete, so no temporary file is left.
  EXPECT_NE(std::filesystem::path(proxy_path).parent_path(), std::filesystem::path(video).parent_path());
  EXPECT_FALSE(std::filesystem::exists(proxy_path + ".part.mp4"));
  EXPECT_TRUE(ScrubProxyIsCurrent(video, proxy_path));
  VideoOpenOptions open_options;
  open_options.use_index_cache = false;
  auto proxy = VideoSource::Open(proxy_path, open_options);
  auto source = VideoSource::Open(video, open_options);
  ASSERT_TRUE(proxy.ok() && source.ok());
  EXPECT_EQ((*proxy)->info().frame_count, 75);
  EXPECT_EQ((*proxy)->info().max_gop, 1);
  EXPECT_EQ((*proxy)->info().num_keyframes, 75);
  for (int f : {0, 37, 74}) {
    cv::Mat small;
    cv::resize(*(*source)->Frame(f), small, cv::Size(160, 120), 0, 0, cv::INTER_AREA);
    const cv::Mat p = *(*proxy)->Frame(f);
    EXPECT_GT(cv::PSNR(p, small), 20.0) << "frame " << f;
    cv::Mat other;
    cv::resize(*(*source)->Frame(f == 74 ? 70 : f + 4), other, cv::Size(160, 120), 0, 0, cv::INTER_AREA);
    EXPECT_LT(cv::norm(p, small, cv::NORM_L1), cv::norm(p, other, cv::NORM_L1)) << "frame " << f;
  }
  // A video changed after its proxy was made makes the proxy stale.
  std::filesystem::last_write_time(video, std::filesystem::last_write_time(proxy_path) + std::chrono::seconds(5));
  EXPECT_FALSE(ScrubProxyIsCurrent(video, proxy_path));
  EXPECT_FALSE(ScrubProxyIsCurrent(video, proxy_path + ".missing"));
}

TEST(ScrubProxyTest, CancelStopsAndRemovesThePartialFile) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("proxy-cancel");
  const std::string video = dir.File("v.mp4");
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=320x240:rate=25:duration=2", "-c:v libx264 -preset ultrafast",
                                 video));
  std::atomic<bool> cancel{true};
  ScrubProxyOptions options;
  options.cancel = &cancel;
  auto result = BuildScrubProxy(video, dir.File("p.mp4"), options);
  ASSERT_TRUE(result.ok()) << result.status().message();
  EXPECT_TRUE(result->cancelled);
  EXPECT_EQ(result->frames_written, 0);
  EXPECT_FALSE(std::filesystem::exists(dir.File("p.mp4")));
  EXPECT_FALSE(std::filesystem::exists(dir.File("p.mp4.part.mp4")));
  // The same through a job (the workstation's Jobs tab): its cancel stops the build.
  Job job("scrub proxy");
  job.RequestCancel();
  ScrubProxyOptions job_options;
  job_options.job = &job;
  auto by_job = BuildScrubProxy(video, dir.File("q.mp4"), job_options);
  ASSERT_TRUE(by_job.ok()) << by_job.status().message();
  EXPECT_TRUE(by_job->cancelled);
  EXPECT_FALSE(std::filesystem::exists(dir.File("q.mp4")));
}

}  // namespace
}  // namespace twinlabel
