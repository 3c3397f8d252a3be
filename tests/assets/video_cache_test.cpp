#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <atomic>
#include <fstream>
#include <mutex>
#include <thread>

#include "assets/frame_cache.h"
#include "assets/image_sequence.h"
#include "assets/video_source.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

TEST(FrameCacheTest, EvictsLeastRecentlyUsedWithinTheByteCap) {
  FrameCache cache(3 * 100);
  const cv::Mat image(10, 10, CV_8UC1, cv::Scalar(1));  // 100 bytes
  cache.Put(1, image, 100);
  cache.Put(2, image, 100);
  cache.Put(3, image, 100);
  EXPECT_TRUE(cache.Get(1).has_value());  // 1 is now the most recent
  cache.Put(4, image, 100);                // evicts 2
  EXPECT_FALSE(cache.Contains(2));
  EXPECT_TRUE(cache.Contains(1));
  EXPECT_TRUE(cache.Contains(3));
  EXPECT_TRUE(cache.Contains(4));
  EXPECT_EQ(cache.stats().bytes, 300u);
  EXPECT_EQ(cache.stats().evictions, 1);
  cache.Put(5, image, 1000);  // larger than the cap: not stored, nothing evicted
  EXPECT_FALSE(cache.Contains(5));
  EXPECT_EQ(cache.stats().entries, 3u);
  EXPECT_FALSE(cache.Get(42).has_value());
  EXPECT_EQ(cache.stats().misses, 1);
}

TEST(NaturalSortTest, OrdersDigitRunsByValue) {
  EXPECT_TRUE(NaturalLess("img2.png", "img10.png"));
  EXPECT_FALSE(NaturalLess("img10.png", "img2.png"));
  EXPECT_TRUE(NaturalLess("frame_009.jpg", "frame_010.jpg"));
  EXPECT_TRUE(NaturalLess("a.png", "B.png"));
  EXPECT_TRUE(NaturalLess("img2.png", "img02.png") != NaturalLess("img02.png", "img2.png"));
  EXPECT_FALSE(NaturalLess("x1", "x1"));
}

TEST(ImageSequenceTest, FolderInNaturalOrderWithSizeChecks) {
  testing::TempDir dir("image-seq");
  for (int i : {10, 2, 1, 33}) {
    cv::Mat image(48, 64, CV_8UC3, cv::Scalar(i, 2 * i, 3 * i));
    cv::imwrite(dir.File("img" + std::to_string(i) + ".png"), image);
  }
  cv::imwrite(dir.File("img40.png"), cv::Mat(48, 64, CV_8UC4, cv::Scalar(40, 80, 120, 255)));  // alpha dropped
  { std::ofstream(dir.File("notes.txt")) << "not an image"; }
  auto source = VideoSource::Open(dir.path().string());
  ASSERT_TRUE(source.ok()) << source.status().message();
  const VideoInfo& info = (*source)->info();
  EXPECT_TRUE(info.is_image_sequence);
  EXPECT_EQ(info.frame_count, 5);
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  const int expected[] = {1, 2, 10, 33, 40};
  for (int f = 0; f < 5; ++f) {
    auto frame = (*source)->Frame(f);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_EQ(frame->type(), CV_8UC3);
    EXPECT_EQ(frame->at<cv::Vec3b>(5, 5)[0], expected[f]) << "frame " << f;
  }
  EXPECT_FALSE((*source)->Frame(5).ok());

  cv::imwrite(dir.File("img50.png"), cv::Mat(20, 20, CV_8UC3, cv::Scalar(0)));
  auto mixed = VideoSource::Open(dir.path().string());
  ASSERT_TRUE(mixed.ok());
  auto wrong = (*mixed)->Frame(5);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("img50.png"), std::string::npos);

  testing::TempDir empty("image-seq-empty");
  EXPECT_FALSE(VideoSource::Open(empty.path().string()).ok());
}

TEST(VideoPrefetchTest, PrefetchFillsFramesAheadAndStaysExact) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("prefetch");
  const std::string path = dir.File("p.mp4");
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=25:duration=4",
                                 "-c:v libx264 -preset ultrafast -g 50 -bf 2", path));
  VideoOpenOptions plain;
  plain.use_index_cache = false;
  auto reference = VideoSource::Open(path, plain);
  ASSERT_TRUE(reference.ok());
  VideoOpenOptions options = plain;
  options.prefetch = true;
  options.prefetch_ahead = 10;
  auto source = VideoSource::Open(path, options);
  ASSERT_TRUE(source.ok()) << source.status().message();
  ASSERT_TRUE((*source)->Frame(30).ok());
  // Give the prefetch thread time to decode ahead (frames 0-30 were decoded for the request, then 31-40 by the
  // prefetch), then the next frames are cache hits. Up to 20 s: a loaded machine may starve the thread.
  for (int wait = 0; wait < 2000 && (*source)->stats().frames_decoded < 41; ++wait)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const int64_t hits_before = (*source)->stats().cache_hits;
  for (int64_t f = 31; f <= 38; ++f) {
    auto a = (*source)->Frame(f);
    auto b = (*reference)->Frame(f);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(testing::HashImage(*a), testing::HashImage(*b)) << "frame " << f;
  }
  EXPECT_GE((*source)->stats().cache_hits - hits_before, 6);
  // Concurrent readers get exact frames too.
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      for (int64_t f = t * 7; f < 100; f += 13) {
        auto a = (*source)->Frame(f);
        if (!a.ok()) { ++mismatches; continue; }
        cv::Mat expected;
        {
          static std::mutex m;
          std::lock_guard<std::mutex> lock(m);
          expected = *(*reference)->Frame(f);
        }
        if (testing::HashImage(*a) != testing::HashImage(expected)) ++mismatches;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(mismatches.load(), 0);
}

}  // namespace
}  // namespace twinlabel
