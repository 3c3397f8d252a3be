#include "ui/frame_fetcher.h"

#include <chrono>

namespace twinlabel::ui {

FrameFetcher::FrameFetcher(FetchFn fetch) : fetch_(std::move(fetch)), thread_([this] { Loop(); }) {}

FrameFetcher::~FrameFetcher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

uint64_t FrameFetcher::Request(int64_t index) {
  uint64_t id;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_) ++dropped_;
    id = next_id_++;
    pending_ = std::make_pair(index, id);
  }
  wake_.notify_one();
  return id;
}

std::optional<FetchedFrame> FrameFetcher::Poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<FetchedFrame> out;
  out.swap(done_);
  return out;
}

bool FrameFetcher::Busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return working_ || pending_.has_value();
}

uint64_t FrameFetcher::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

void FrameFetcher::Loop() {
  for (;;) {
    std::pair<int64_t, uint64_t> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || pending_.has_value(); });
      if (stop_) return;
      job = *pending_;
      pending_.reset();
      working_ = true;
    }
    FetchedFrame result;
    result.index = job.first;
    result.request_id = job.second;
    const auto start = std::chrono::steady_clock::now();
    try {
      StatusOr<cv::Mat> frame = fetch_(job.first);
      if (frame.ok()) result.image = std::move(frame).value();
      else result.error = frame.status().message();
    } catch (const std::exception& e) {
      result.error = std::string("decoder error: ") + e.what();
    }
    result.decode_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = std::move(result);
    working_ = false;
  }
}

}  // namespace twinlabel::ui
