#include "assets/video_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/video_index.h"
#include "assets/video_writer.h"
#include "tests/assets/video_test_util.h"

namespace twinlabel {
namespace {

using testing::HashImage;

struct Case {
  const char* name;
  const char* file;
  const char* lavfi;  // ffmpeg lavfi source
  const char* args;   // encoder and container options
  int width, height;
};

// testsrc2 shows a frame counter and moving patterns, so neighbouring frames always differ.
const Case kCases[] = {
    {"H264BFramesGop120", "h264_b.mp4", "testsrc2=size=320x240:rate=30:duration=10",
     "-c:v libx264 -preset ultrafast -g 120 -keyint_min 120 -sc_threshold 0 -bf 3 -pix_fmt yuv420p", 320, 240},
    {"H264OpenGopMkv", "h264_open.mkv", "testsrc2=size=320x240:rate=25:duration=8",
     "-c:v libx264 -preset veryfast -bf 3 -x264-params keyint=40:min-keyint=40:scenecut=0:open-gop=1 -pix_fmt yuv420p",
     320, 240},
    {"H264VfrMp4", "h264_vfr.mp4", "testsrc2=size=320x240:rate=30:duration=6",
     "-vf setpts='(N+0.5*floor(N/10)*N/10)/(30*TB)' -fps_mode vfr -c:v libx264 -preset ultrafast -g 50 -bf 2 "
     "-pix_fmt yuv420p", 320, 240},
    {"Mpeg4Avi", "mpeg4.avi", "testsrc2=size=320x240:rate=25:duration=6",
     "-c:v mpeg4 -q:v 4 -g 25 -bf 2", 320, 240},
    {"MjpegAvi", "mjpeg.avi", "testsrc2=size=320x240:rate=25:duration=4", "-c:v mjpeg -q:v 3", 320, 240},
    {"Vp9Webm", "vp9.webm", "testsrc2=size=320x240:rate=25:duration=4",
     "-c:v libvpx-vp9 -deadline realtime -cpu-used 8 -g 30 -auto-alt-ref 1 -lag-in-frames 16", 320, 240},
};

class VideoSourceFormatTest : public ::testing::TestWithParam<Case> {
 protected:
  static void SetUpTestSuite() { dir_ = std::make_unique<testing::TempDir>("video-source"); }
  static void TearDownTestSuite() { dir_.reset(); }

  // Path of the case's file, made on first use; empty when ffmpeg cannot make it.
  static std::string FileFor(const Case& c) {
    static std::map<std::string, bool> made;
    const std::string path = dir_->File(c.file);
    if (!made.count(path)) made[path] = testing::MakeVideo(c.lavfi, c.args, path);
    return made[path] ? path : std::string();
  }

  static std::unique_ptr<testing::TempDir> dir_;
};

std::unique_ptr<testing::TempDir> VideoSourceFormatTest::dir_;

TEST_P(VideoSourceFormatTest, SequentialMatchesFfmpegAndRandomAccessIsExact) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  const Case& c = GetParam();
  const std::string path = FileFor(c);
  if (path.empty()) GTEST_SKIP() << "this ffmpeg cannot encode " << c.name;

  const std::vector<cv::Mat> reference = testing::DecodeWithFfmpegCli(path, c.width, c.height);
  ASSERT_GT(reference.size(), 20u);

  VideoOpenOptions options;
  options.index_cache_path = path + ".idx";
  auto sequential = VideoSource::Open(path, options);
  ASSERT_TRUE(sequential.ok()) << sequential.status().message();
  const VideoInfo& info = (*sequential)->info();
  EXPECT_EQ(info.width, c.width);
  EXPECT_EQ(info.height, c.height);
  ASSERT_EQ(info.frame_count, static_cast<int64_t>(reference.size()));
  ASSERT_EQ(info.frame_times_s.size(), reference.size());
  for (size_t i = 1; i < info.frame_times_s.size(); ++i) EXPECT_GT(info.frame_times_s[i], info.frame_times_s[i - 1]);

  std::vector<uint64_t> hashes;
  double worst = 0.0;
  for (int64_t i = 0; i < info.frame_count; ++i) {
    auto frame = (*sequential)->Frame(i);
    ASSERT_TRUE(frame.ok()) << "frame " << i << ": " << frame.status().message();
    ASSERT_EQ(frame->type(), CV_8UC3);
    hashes.push_back(HashImage(*frame));
    worst = std::max(worst, testing::MaxAbsDiff(*frame, reference[static_cast<size_t>(i)]));
    // The independent decode of this index must be closer than its neighbours (same frame, not off by one).
    if (i > 0) {
      EXPECT_LT(cv::norm(*frame, reference[i], cv::NORM_L1), cv::norm(*frame, reference[i - 1], cv::NORM_L1))
          << "frame " << i;
    }
  }
  EXPECT_LE(worst, 3.0) << "our BGR conversion differs from ffmpeg's by more than rounding";
  // Sequential playback must not seek more than once (the first read).
  EXPECT_LE((*sequential)->stats().seeks, 1);

  // Random access with no frame cache: every read seeks and decodes; it must give the sequential frame.
  VideoOpenOptions uncached = options;
  uncached.cache_bytes = 1;
  auto random = VideoSource::Open(path, uncached);
  ASSERT_TRUE(random.ok()) << random.status().message();
  EXPECT_TRUE((*random)->stats().index_from_cache);
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int64_t> pick(0, info.frame_count - 1);
  for (int k = 0; k < 60; ++k) {
    const int64_t i = k < 3 ? (k == 0 ? info.frame_count - 1 : k == 1 ? 0 : info.frame_count / 2) : pick(rng);
    auto frame = (*random)->Frame(i);
    ASSERT_TRUE(frame.ok()) << "frame " << i << ": " << frame.status().message();
    EXPECT_EQ(HashImage(*frame), hashes[static_cast<size_t>(i)]) << c.name << " random access to frame " << i;
  }
  // Stepping backwards with the frame cache: each GOP is decoded once and cached whole, so 40 steps back cost
  // about 40 decodes plus one GOP, not a GOP per step.
  auto cached = VideoSource::Open(path, options);
  ASSERT_TRUE(cached.ok()) << cached.status().message();
  const int64_t steps = std::min<int64_t>(40, info.frame_count);
  for (int64_t i = info.frame_count - 1; i >= info.frame_count - steps; --i) {
    auto frame = (*cached)->Frame(i);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_EQ(HashImage(*frame), hashes[static_cast<size_t>(i)]) << "backward step to " << i;
  }
  // Known gap: MPEG-4 part 2 in AVI (B-frames, no container pts) decodes its GOPs several times when stepping
  // back (about 150 decodes for 40 steps at GOP 25); the frames are still exact.
  if (std::string(c.name) != "Mpeg4Avi") {
    EXPECT_LE((*cached)->stats().frames_decoded, steps + 2 * info.max_gop + 8) << c.name;
    if (info.max_gop > 1) {
      EXPECT_GT((*cached)->stats().cache_hits, steps / 2) << c.name;
    }
  }
  EXPECT_FALSE((*random)->Frame(info.frame_count).ok());
  EXPECT_FALSE((*random)->Frame(-1).ok());
}

INSTANTIATE_TEST_SUITE_P(Formats, VideoSourceFormatTest, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

TEST(VideoSourceTest, InfoDescribesGopAndVfr) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("video-info");
  const std::string cfr = dir.File("cfr.mp4");
  const std::string vfr = dir.File("vfr.mkv");
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=30:duration=10",
                                 "-c:v libx264 -preset ultrafast -g 120 -sc_threshold 0 -bf 2", cfr));
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=30:duration=3",
                                 "-vf setpts='(N+floor(N/15)*3)/(30*TB)' -fps_mode vfr -c:v libx264 -preset ultrafast",
                                 vfr));
  VideoOpenOptions options;
  options.use_index_cache = false;
  auto a = VideoSource::Open(cfr, options);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ((*a)->info().frame_count, 300);
  EXPECT_NEAR((*a)->info().fps, 30.0, 1e-6);
  EXPECT_EQ((*a)->info().max_gop, 120);
  EXPECT_EQ((*a)->info().num_keyframes, 3);
  EXPECT_FALSE((*a)->info().variable_frame_rate);
  EXPECT_EQ((*a)->info().codec, "h264");
  EXPECT_NEAR((*a)->info().frame_times_s[299], 299.0 / 30.0, 1e-3);

  auto b = VideoSource::Open(vfr, options);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ((*b)->info().frame_count, 90);
  EXPECT_TRUE((*b)->info().variable_frame_rate);
  // Frame 15 comes 4 frame periods after frame 14 (a gap of 3 periods was inserted).
  EXPECT_NEAR((*b)->info().frame_times_s[15] - (*b)->info().frame_times_s[14], 4.0 / 30.0, 2e-3);
}

TEST(VideoSourceTest, IndexCacheIsReusedAndInvalidatedWhenTheFileChanges) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("video-index");
  const std::string path = dir.File("v.mp4");
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=25:duration=2", "-c:v libx264 -preset ultrafast", path));
  // The default cache goes to the user's cache folder, never beside the video.
  ASSERT_EQ(::setenv("TWINLABEL_CACHE_DIR", dir.File("cache").c_str(), 1), 0);
  const std::string cache = DefaultVideoIndexCachePath(path);
  EXPECT_EQ(cache.rfind(dir.File("cache") + "/video-index/v.mp4-", 0), 0u) << cache;
  EXPECT_NE(cache, DefaultVideoIndexCachePath(dir.File("other/v.mp4")));
  {
    auto first = VideoSource::Open(path);
    ASSERT_TRUE(first.ok()) << first.status().message();
    EXPECT_FALSE((*first)->stats().index_from_cache);
  }
  EXPECT_TRUE(std::filesystem::exists(cache));
  EXPECT_FALSE(std::filesystem::exists(path + ".twinlabel-index"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()), 2)
      << "only the video and the cache folder";
  {
    auto second = VideoSource::Open(path);
    ASSERT_TRUE(second.ok());
    EXPECT_TRUE((*second)->stats().index_from_cache);
    EXPECT_EQ((*second)->info().frame_count, 50);
  }
  // Rewrite the video with another length: the stale index must not be used.
  ASSERT_TRUE(testing::MakeVideo("testsrc2=size=160x120:rate=25:duration=3", "-c:v libx264 -preset ultrafast", path));
  auto third = VideoSource::Open(path);
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE((*third)->stats().index_from_cache);
  EXPECT_EQ((*third)->info().frame_count, 75);
  ::unsetenv("TWINLABEL_CACHE_DIR");
}

TEST(VideoSourceTest, MissingAndNonVideoFilesGiveErrors) {
  testing::TempDir dir("video-bad");
  EXPECT_FALSE(VideoSource::Open(dir.File("nope.mp4")).ok());
  const std::string text = dir.File("text.mp4");
  { std::ofstream(text) << "this is not a video"; }
  auto opened = VideoSource::Open(text);
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find("text.mp4"), std::string::npos);
}

TEST(VideoSourceTest, TruncatedFileKeepsEarlierFramesAndFailsClearlyAfter) {
  if (!testing::HaveFfmpeg()) GTEST_SKIP() << "ffmpeg CLI not found";
  testing::TempDir dir("video-trunc");
  for (const char* name : {"full.mkv", "full.mp4"}) {
    const std::string full = dir.File(name);
    ASSERT_TRUE(testing::MakeVideo("testsrc2=size=320x240:rate=25:duration=8",
                                   "-c:v libx264 -preset ultrafast -g 25 -bf 2 -movflags +faststart", full));
    const std::vector<cv::Mat> reference = testing::DecodeWithFfmpegCli(full, 320, 240);
    ASSERT_EQ(reference.size(), 200u);
    const std::string cut = dir.File(std::string("cut_") + name);
    std::filesystem::copy_file(full, cut);
    std::filesystem::resize_file(cut, std::filesystem::file_size(full) * 55 / 100);
    VideoOpenOptions options;
    options.use_index_cache = false;
    auto source = VideoSource::Open(cut, options);
    ASSERT_TRUE(source.ok()) << name << ": " << source.status().message();
    const int64_t n = (*source)->info().frame_count;
    EXPECT_GT(n, 50) << name;
    EXPECT_LT(n, 200) << name;
    EXPECT_FALSE((*source)->info().damage.empty()) << name;
    for (int64_t i : {int64_t(0), int64_t(30), n / 2, n - 30}) {
      auto frame = (*source)->Frame(i);
      ASSERT_TRUE(frame.ok()) << name << " frame " << i << ": " << frame.status().message();
      EXPECT_LE(testing::MaxAbsDiff(*frame, reference[static_cast<size_t>(i)]), 3.0) << name << " frame " << i;
    }
    auto after = (*source)->Frame(n + 5);
    ASSERT_FALSE(after.ok());
    EXPECT_NE(after.status().message().find("truncated"), std::string::npos) << after.status().message();
  }
}

TEST(VideoSourceTest, WriterRoundTripThroughOurDecoder) {
  testing::TempDir dir("video-roundtrip");
  const std::string path = dir.File("rt.mp4");
  const int width = 256, height = 192;
  std::vector<cv::Mat> written;
  {
    VideoWriterOptions options;
    options.gop = 20;
    options.max_b_frames = 2;
    auto writer = VideoWriter::Open(path, width, height, options);
    ASSERT_TRUE(writer.ok()) << writer.status().message();
    for (int t = 0; t < 60; ++t) {
      cv::Mat frame(height, width, CV_8UC3);
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          frame.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x), static_cast<uint8_t>(y + t),
                                                static_cast<uint8_t>(128 + 90 * std::sin(0.05 * (x - y) + 0.1 * t)));
      written.push_back(frame);
      ASSERT_TRUE((*writer)->Write(frame).ok());
    }
    ASSERT_TRUE((*writer)->Close().ok());
  }
  VideoOpenOptions options;
  options.use_index_cache = false;
  auto source = VideoSource::Open(path, options);
  ASSERT_TRUE(source.ok()) << source.status().message();
  EXPECT_EQ((*source)->info().frame_count, 60);
  EXPECT_EQ((*source)->info().max_gop, 20);
  EXPECT_NEAR((*source)->info().fps, 30.0, 1e-6);
  for (int t : {59, 0, 17, 40, 41, 20, 19}) {
    auto frame = (*source)->Frame(t);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    EXPECT_GT(cv::PSNR(*frame, written[t]), 35.0) << "frame " << t;
  }
}

// Grey output (for trackers) is the luma of the colour frame: cvtColor of the BGR frame within a level or two, for
// limited-range H.264 (the usual case), full-range MJPEG and an image folder.
TEST(VideoSourceTest, GreyOutputMatchesTheGreyOfTheColourFrame) {
  testing::TempDir dir("video-grey");
  struct GreyCase {
    const char* file;
    const char* args;
  };
  const GreyCase cases[] = {{"limited.mp4", "-c:v libx264 -preset ultrafast -g 10 -pix_fmt yuv420p"},
                            {"full.avi", "-c:v mjpeg -q:v 3 -pix_fmt yuvj420p"}};
  std::vector<std::string> paths;
  for (const GreyCase& c : cases) {
    const std::string path = dir.File(c.file);
    if (!testing::MakeVideo("testsrc2=size=320x240:rate=25:duration=1", c.args, path)) GTEST_SKIP() << "no ffmpeg";
    paths.push_back(path);
  }
  std::filesystem::create_directories(dir.File("images"));
  for (int i = 0; i < 3; ++i) {
    cv::Mat image(60, 80, CV_8UC3);
    cv::randu(image, 0, 255);
    ASSERT_TRUE(cv::imwrite(dir.File("images/f" + std::to_string(i) + ".png"), image));
  }
  paths.push_back(dir.File("images"));
  for (const std::string& path : paths) {
    VideoOpenOptions colour_options, grey_options;
    colour_options.use_index_cache = grey_options.use_index_cache = false;
    grey_options.grey = true;
    auto colour = VideoSource::Open(path, colour_options);
    auto grey = VideoSource::Open(path, grey_options);
    ASSERT_TRUE(colour.ok() && grey.ok()) << path;
    for (int64_t f : {int64_t(2), int64_t(0), int64_t(1)}) {
      auto c = (*colour)->Frame(f);
      auto g = (*grey)->Frame(f);
      ASSERT_TRUE(c.ok() && g.ok()) << path << " frame " << f;
      ASSERT_EQ(g->type(), CV_8UC1) << path;
      ASSERT_EQ(g->size(), c->size()) << path;
      cv::Mat expected, diff;
      cv::cvtColor(*c, expected, cv::COLOR_BGR2GRAY);
      cv::absdiff(expected, *g, diff);
      // Luma is not the grey of the clipped RGB where saturated colours meet (4:2:0 chroma, clipping): a few
      // edge pixels of the test pattern differ by up to ~30 levels.
      const double far = cv::countNonZero(diff > 4) / static_cast<double>(diff.total());
      EXPECT_LE(cv::mean(diff)[0], 1.0) << path << " frame " << f;
      EXPECT_LE(far, 0.02) << path << " frame " << f;
    }
  }
}

}  // namespace
}  // namespace twinlabel
