#include "session/thumbnail_fetcher.h"

#include <opencv2/imgproc.hpp>

namespace twinlabel {

ThumbnailFetcher::ThumbnailFetcher(std::shared_ptr<VideoSource> video, int width)
    : video_(std::move(video)), width_(width), thread_([this] { Loop(); }) {}

ThumbnailFetcher::~ThumbnailFetcher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void ThumbnailFetcher::Request(const std::vector<int64_t>& frames) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_.assign(frames.begin(), frames.end());
  }
  wake_.notify_one();
}

void ThumbnailFetcher::Loop() {
  for (;;) {
    int64_t index;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !pending_.empty(); });
      if (stop_) return;
      index = pending_.front();
      pending_.pop_front();
    }
    FetchedFrame out;
    out.index = index;
    StatusOr<cv::Mat> frame = video_->Frame(index);
    if (frame.ok()) {
      const double s = static_cast<double>(width_) / frame->cols;
      cv::resize(*frame, out.image, cv::Size(width_, std::max(1, static_cast<int>(frame->rows * s + 0.5))), 0, 0,
                 cv::INTER_AREA);
    } else {
      out.error = frame.status().message();
    }
    results_.Push(std::move(out));
  }
}

}  // namespace twinlabel
