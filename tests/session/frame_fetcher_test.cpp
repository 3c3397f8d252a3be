#include "session/frame_fetcher.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <thread>

namespace twinlabel {
namespace {

std::optional<FetchedFrame> WaitForFrame(FrameFetcher& fetcher) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < until) {
    if (auto f = fetcher.Poll()) return f;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return std::nullopt;
}

TEST(FrameFetcher, DeliversTheFrameWithItsRequestAndTheDecoderErrors) {
  FrameFetcher fetcher([](int64_t index) -> StatusOr<cv::Mat> {
    if (index == 7) return Status::Error("frame 7 is missing");
    if (index == 8) throw std::runtime_error("corrupt packet");
    return cv::Mat(4, 6, CV_8UC3, cv::Scalar::all(static_cast<double>(index)));
  });
  const uint64_t id = fetcher.Request(3);
  auto f = WaitForFrame(fetcher);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 3);
  EXPECT_EQ(f->request_id, id);
  EXPECT_TRUE(f->error.empty());
  ASSERT_EQ(f->image.cols, 6);
  EXPECT_EQ(f->image.at<cv::Vec3b>(0, 0)[0], 3);
  EXPECT_GE(f->decode_ms, 0.0);

  fetcher.Request(7);
  f = WaitForFrame(fetcher);
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->image.empty());
  EXPECT_EQ(f->error, "frame 7 is missing");

  fetcher.Request(8);  // a decoder that throws must not take the worker (or the workstation) down
  f = WaitForFrame(fetcher);
  ASSERT_TRUE(f);
  EXPECT_NE(f->error.find("corrupt packet"), std::string::npos);
  fetcher.Request(4);
  f = WaitForFrame(fetcher);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 4);
  EXPECT_FALSE(fetcher.Busy());
}

}  // namespace
}  // namespace twinlabel
