#pragma once
// Thread-safe hand-over of results from workers to the UI thread: producers Push, the UI drains once per frame
// with TryPopAll, which never waits for work (it holds the lock only to swap the buffer out).
#include <cstddef>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace twinlabel {

template <typename T>
class ResultQueue {
 public:
  // Appends one result (any thread).
  void Push(T value) {
    std::lock_guard<std::mutex> lock(mutex_);
    items_.push_back(std::move(value));
  }

  // Takes every result pushed so far, oldest first; empty when there is none. Never blocks on producers' work.
  std::vector<T> TryPopAll() {
    std::vector<T> out;
    std::lock_guard<std::mutex> lock(mutex_);
    out.swap(items_);
    return out;
  }

  // Takes the oldest result, if any.
  std::optional<T> TryPop() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (items_.empty()) return std::nullopt;
    std::optional<T> out(std::move(items_.front()));
    items_.erase(items_.begin());
    return out;
  }

  size_t Size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  bool Empty() const { return Size() == 0; }

 private:
  mutable std::mutex mutex_;
  std::vector<T> items_;
};

}  // namespace twinlabel
