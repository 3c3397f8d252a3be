#pragma once
// Background decoding of film-strip thumbnails: the UI asks for a list of frames, one worker decodes and shrinks
// them in order; a new list replaces the frames not yet started (latest wins). Results are polled per UI frame.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "assets/video_source.h"
#include "core/result_queue.h"
#include "session/frame_fetcher.h"

namespace twinlabel {

class ThumbnailFetcher {
 public:
  // Thumbnails are `width` pixels wide (aspect kept), BGR.
  ThumbnailFetcher(std::shared_ptr<VideoSource> video, int width);
  ~ThumbnailFetcher();
  void Request(const std::vector<int64_t>& frames);
  std::vector<FetchedFrame> Poll() { return results_.TryPopAll(); }

 private:
  void Loop();
  std::shared_ptr<VideoSource> video_;
  int width_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<int64_t> pending_;
  bool stop_ = false;
  ResultQueue<FetchedFrame> results_;
  std::thread thread_;
};

}  // namespace twinlabel
