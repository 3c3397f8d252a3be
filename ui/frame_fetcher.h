#pragma once
// Background decoding for the UI thread: the UI requests frame indices, one worker decodes the most recent
// request only (latest wins: requests made while it was busy are dropped), and the UI polls for the result.
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "core/status.h"

namespace twinlabel::ui {

// One finished fetch: the frame (BGR) or the error message.
struct FetchedFrame {
  int64_t index = -1;
  uint64_t request_id = 0;
  cv::Mat image;
  std::string error;
  double decode_ms = 0;
};

class FrameFetcher {
 public:
  using FetchFn = std::function<StatusOr<cv::Mat>(int64_t index)>;
  // fetch runs on the worker thread only (it must be safe to call from there, e.g. VideoSource::Frame).
  explicit FrameFetcher(FetchFn fetch);
  ~FrameFetcher();
  FrameFetcher(const FrameFetcher&) = delete;
  FrameFetcher& operator=(const FrameFetcher&) = delete;

  // Asks for a frame; replaces any request not yet started. Returns the request id. Never blocks on decoding.
  uint64_t Request(int64_t index);
  // The newest finished frame not yet polled (older finished frames are dropped).
  std::optional<FetchedFrame> Poll();
  // True while a request is pending or being decoded.
  bool Busy() const;
  // Number of requests dropped because a newer one arrived before they started.
  uint64_t dropped() const;

 private:
  void Loop();
  FetchFn fetch_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<std::pair<int64_t, uint64_t>> pending_;
  std::optional<FetchedFrame> done_;
  bool working_ = false;
  bool stop_ = false;
  uint64_t next_id_ = 1;
  uint64_t dropped_ = 0;
  std::thread thread_;
};

}  // namespace twinlabel::ui
