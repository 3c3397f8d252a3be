#pragma once
// Background decoding for the UI thread: the UI requests frame indices, one worker decodes the most recent
// request only (latest wins: requests made while it was busy are dropped), and the UI polls for the result.
#include <cstdint>
#include <functional>
#include <optional>
#include <opencv2/core.hpp>
#include <string>

#include "core/status.h"
#include "session/latest_wins_worker.h"

namespace twinlabel {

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

  // Asks for a frame; replaces any request not yet started. Returns the request id. Never blocks on decoding.
  uint64_t Request(int64_t index) { return worker_.Request(index); }
  // The newest finished frame not yet polled (older finished frames are dropped).
  std::optional<FetchedFrame> Poll();
  // True while a request is pending or being decoded.
  bool Busy() const { return worker_.Busy(); }
  // Number of requests dropped because a newer one arrived before they started.
  uint64_t dropped() const { return worker_.dropped(); }

 private:
  LatestWinsWorker<FetchedFrame> worker_;
};

}  // namespace twinlabel
