#pragma once
// Least-recently-used cache of decoded frames keyed by frame index, capped in bytes. Not thread-safe: the owner
// (a VideoSource) serialises access.
#include <cstddef>
#include <cstdint>
#include <list>
#include <opencv2/core.hpp>
#include <optional>
#include <unordered_map>
#include <utility>

namespace twinlabel {

// Hit/miss counters and the current footprint of a cache.
struct FrameCacheStats {
  int64_t hits = 0;
  int64_t misses = 0;
  int64_t evictions = 0;
  size_t bytes = 0;
  size_t entries = 0;
};

// LRU map index -> Value where each entry declares its size in bytes; inserting beyond the cap evicts the least
// recently used entries. An entry larger than the whole cap is not stored.
template <typename Value>
class LruByteCache {
 public:
  explicit LruByteCache(size_t capacity_bytes) : capacity_(capacity_bytes) {}

  // The value for `key` (marked most recently used), or nothing.
  std::optional<Value> Get(int64_t key) {
    auto it = map_.find(key);
    if (it == map_.end()) {
      ++stats_.misses;
      return std::nullopt;
    }
    order_.splice(order_.begin(), order_, it->second);
    ++stats_.hits;
    return it->second->value;
  }

  // Whether `key` is cached, without touching the LRU order or the counters.
  bool Contains(int64_t key) const { return map_.count(key) != 0; }

  // Inserts or replaces `key`, then evicts old entries until the footprint fits the cap.
  void Put(int64_t key, Value value, size_t bytes) {
    Erase(key);
    if (bytes > capacity_) return;
    order_.push_front(Entry{key, std::move(value), bytes});
    map_[key] = order_.begin();
    stats_.bytes += bytes;
    while (stats_.bytes > capacity_ && !order_.empty()) {
      Erase(order_.back().key);
      ++stats_.evictions;
    }
    stats_.entries = map_.size();
  }

  void Erase(int64_t key) {
    auto it = map_.find(key);
    if (it == map_.end()) return;
    stats_.bytes -= it->second->bytes;
    order_.erase(it->second);
    map_.erase(it);
    stats_.entries = map_.size();
  }

  void Clear() {
    order_.clear();
    map_.clear();
    stats_.bytes = 0;
    stats_.entries = 0;
  }

  size_t capacity() const { return capacity_; }
  const FrameCacheStats& stats() const { return stats_; }

 private:
  struct Entry {
    int64_t key;
    Value value;
    size_t bytes;
  };
  size_t capacity_;
  std::list<Entry> order_;  // most recently used first
  std::unordered_map<int64_t, typename std::list<Entry>::iterator> map_;
  FrameCacheStats stats_;
};

// The cache used for decoded BGR images (image sequences, stereo splits).
using FrameCache = LruByteCache<cv::Mat>;

// Bytes held by an image's pixels.
inline size_t ImageBytes(const cv::Mat& image) { return image.total() * image.elemSize(); }

}  // namespace twinlabel
