#pragma once
// A single background worker for the UI where the latest request wins: scrubbing the timeline or moving the pose
// asks for new work faster than it finishes, and only the newest request matters. Used by the frame fetcher
// (session/frame_fetcher.h) and the Learned tab's live preview (session/learned_preview.h).
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace twinlabel {

// One worker thread that runs `fn(key)` for the most recent request only: a request made while the worker is
// busy replaces any request not started yet (counted in dropped()); Poll gives the newest finished result.
template <typename Result>
class LatestWinsWorker {
 public:
  using Fn = std::function<Result(int64_t key)>;
  explicit LatestWinsWorker(Fn fn) : fn_(std::move(fn)), thread_([this] { Loop(); }) {}
  ~LatestWinsWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  LatestWinsWorker(const LatestWinsWorker&) = delete;
  LatestWinsWorker& operator=(const LatestWinsWorker&) = delete;

  // Asks for `key`; returns the request id (increasing). Never blocks on the work.
  uint64_t Request(int64_t key) {
    uint64_t id;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (pending_) ++dropped_;
      id = next_id_++;
      pending_ = std::make_pair(key, id);
    }
    wake_.notify_one();
    return id;
  }
  // The newest finished result not yet polled, with its key and request id.
  struct Done {
    int64_t key = -1;
    uint64_t request_id = 0;
    Result result;
  };
  std::optional<Done> Poll() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<Done> out;
    out.swap(done_);
    return out;
  }
  bool Busy() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return working_ || pending_.has_value();
  }
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  uint64_t completed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return completed_;
  }

 private:
  void Loop() {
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
      Done d{job.first, job.second, fn_(job.first)};
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = std::move(d);
      working_ = false;
      ++completed_;
    }
  }
  Fn fn_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<std::pair<int64_t, uint64_t>> pending_;
  std::optional<Done> done_;
  bool working_ = false, stop_ = false;
  uint64_t next_id_ = 1, dropped_ = 0, completed_ = 0;
  std::thread thread_;  // last: started after the members it uses
};

}  // namespace twinlabel
