// Exact random seeking (assets/video_ffmpeg_source.cpp) on small generated H.264 files: every jump returns the
// pixels sequential decoding gives, lands on the target's own keyframe (the mp4 demuxer lands one GOP early when
// asked by the key's dts), and skips the non-reference frames before its target; steps still cache whole GOPs.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "assets/video_source.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

using testing::HashImage;

constexpr int kGop = 12;

class VideoSeekTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<testing::TempDir>("video-seek");
    // 72 frames 160x128, closed GOPs of 12, 3 B-frames with a B pyramid (some B-frames are references): the shape
    // of a laparoscope recording, small enough to decode in milliseconds.
    const std::string args = "-c:v libx264 -preset ultrafast -g " + std::to_string(kGop) + " -keyint_min " +
                             std::to_string(kGop) + " -sc_threshold 0 -bf 3 -x264-params b-pyramid=normal "
                             "-pix_fmt yuv420p";
    const std::string mp4 = dir_->File("seek.mp4");
    if (testing::HaveFfmpeg() && testing::MakeVideo("testsrc2=size=160x128:rate=24:duration=3", args, mp4)) path_ = mp4;
    if (!path_.empty()) {
      VideoOpenOptions options;
      options.use_index_cache = false;
      auto sequential = VideoSource::Open(path_, options);
      if (sequential.ok()) {
        for (int64_t i = 0; i < (*sequential)->info().frame_count; ++i) {
          auto frame = (*sequential)->Frame(i);
          if (!frame.ok()) break;
          hashes_.push_back(HashImage(*frame));
        }
      }
    }
  }
  static void TearDownTestSuite() { dir_.reset(); }

  void SetUp() override {
    if (path_.empty()) GTEST_SKIP() << "the ffmpeg CLI with libx264 is needed to make the test video";
    ASSERT_EQ(hashes_.size(), 72u) << "sequential decoding of the test video failed";
  }

  static std::unique_ptr<VideoSource> Open(bool skip, size_t cache_bytes) {
    VideoOpenOptions options;
    options.use_index_cache = false;
    options.cache_bytes = cache_bytes;
    options.skip_nonref_on_jump = skip;
    auto source = VideoSource::Open(path_, options);
    EXPECT_TRUE(source.ok()) << source.status().message();
    return source.ok() ? std::move(source).value() : nullptr;
  }

  static std::unique_ptr<testing::TempDir> dir_;
  static std::string path_;
  static std::vector<uint64_t> hashes_;
};

std::unique_ptr<testing::TempDir> VideoSeekTest::dir_;
std::string VideoSeekTest::path_;
std::vector<uint64_t> VideoSeekTest::hashes_;

TEST_F(VideoSeekTest, RandomJumpsGiveTheSequentialPixelsFromTheirOwnKeyframe) {
  auto skipping = Open(/*skip=*/true, /*cache_bytes=*/1);
  auto plain = Open(/*skip=*/false, /*cache_bytes=*/1);
  ASSERT_TRUE(skipping && plain);
  EXPECT_EQ(skipping->info().max_gop, kGop);
  const int64_t n = static_cast<int64_t>(hashes_.size());
  std::mt19937 rng(7);
  std::uniform_int_distribution<int64_t> pick(0, n - 1);
  std::vector<int64_t> targets = {n - 1, 0, n / 2, kGop, kGop - 1, 2 * kGop + 1};
  while (targets.size() < 40) {
    const int64_t t = pick(rng);
    if (std::abs(t - targets.back()) > 1) targets.push_back(t);  // jumps only
  }
  int64_t skipped_outputs = 0, plain_outputs = 0;
  for (int64_t t : targets) {
    for (VideoSource* source : {skipping.get(), plain.get()}) {
      const int64_t before = source->stats().frames_decoded;
      auto frame = source->Frame(t);
      ASSERT_TRUE(frame.ok()) << "frame " << t << ": " << frame.status().message();
      EXPECT_EQ(HashImage(*frame), hashes_[static_cast<size_t>(t)]) << "jump to frame " << t;
      const int64_t outputs = source->stats().frames_decoded - before;
      // From the target's own keyframe: at most the frames from it to the target (a GOP), never the GOP before.
      EXPECT_LE(outputs, t % kGop + 1 + 3) << "jump to frame " << t << " decoded from an earlier keyframe";
      (source == skipping.get() ? skipped_outputs : plain_outputs) += outputs;
    }
  }
  // Skipping the non-reference B-frames before the target is real: fewer frames come out of the decoder.
  EXPECT_LT(skipped_outputs, plain_outputs * 9 / 10);
}

TEST_F(VideoSeekTest, StepsAfterAJumpAreExactAndCachedWhole) {
  auto source = Open(/*skip=*/true, size_t(1) << 28);
  ASSERT_TRUE(source);
  const int64_t start = 3 * kGop + 9;
  ASSERT_TRUE(source->Frame(start).ok());
  // Stepping back over two GOPs, then forward again: each frame exact. The four GOPs touched are decoded about once
  // each (the jump skipped some frames of the first, so it is decoded again whole; forward past the jump's target
  // decodes its GOP on), not once per step.
  const int64_t decoded_before = source->stats().frames_decoded;
  for (int64_t i = start - 1; i >= start - 2 * kGop; --i) {
    auto frame = source->Frame(i);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_EQ(HashImage(*frame), hashes_[static_cast<size_t>(i)]) << "step back to " << i;
  }
  for (int64_t i = start - 2 * kGop + 1; i <= start + 5; ++i) {
    auto frame = source->Frame(i);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_EQ(HashImage(*frame), hashes_[static_cast<size_t>(i)]) << "step forward to " << i;
  }
  EXPECT_LE(source->stats().frames_decoded - decoded_before, 4 * kGop + 8);
  EXPECT_GT(source->stats().cache_hits, 2 * kGop - 4);
}

}  // namespace
}  // namespace twinlabel
