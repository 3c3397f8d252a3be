#include "core/thread_pool.h"

#include <algorithm>
#include <exception>
#include <stdexcept>

namespace twinlabel {
namespace {

thread_local const ThreadPool* current_pool = nullptr;

}  // namespace

ThreadPool::ThreadPool(int num_threads) {
  const int n = num_threads > 0 ? num_threads : DefaultThreads();
  workers_.reserve(n);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this]() { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  task_available_.notify_all();
  for (std::thread& t : workers_) t.join();
}

int ThreadPool::DefaultThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

void ThreadPool::Enqueue(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) throw std::logic_error("ThreadPool: Submit after destruction began");
    queue_.push_back(std::move(task));
  }
  task_available_.notify_one();
}

void ThreadPool::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this]() { return queue_.empty() && active_ == 0; });
}

bool ThreadPool::IsWorkerThread() const { return current_pool == this; }

void ThreadPool::WorkerLoop() {
  current_pool = this;
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      task_available_.wait(lock, [this]() { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      task = std::move(queue_.front());
      queue_.pop_front();
      ++active_;
    }
    task();  // packaged_task stores exceptions in the future
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --active_;
      if (queue_.empty() && active_ == 0) idle_.notify_all();
    }
  }
}

std::vector<std::pair<int64_t, int64_t>> ChunkRanges(int64_t begin, int64_t end, int num_chunks) {
  std::vector<std::pair<int64_t, int64_t>> ranges;
  const int64_t count = end - begin;
  if (count <= 0) return ranges;
  const int64_t chunks = std::min<int64_t>(std::max(num_chunks, 1), count);
  const int64_t base = count / chunks, extra = count % chunks;
  ranges.reserve(chunks);
  int64_t b = begin;
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t e = b + base + (c < extra ? 1 : 0);
    ranges.emplace_back(b, e);
    b = e;
  }
  return ranges;
}

void ParallelForChunks(ThreadPool& pool, int64_t begin, int64_t end, int num_chunks,
                       const std::function<void(int, int64_t, int64_t)>& fn) {
  const auto ranges = ChunkRanges(begin, end, num_chunks > 0 ? num_chunks : pool.NumThreads());
  if (ranges.empty()) return;
  if (pool.IsWorkerThread() || ranges.size() == 1) {
    for (size_t c = 0; c < ranges.size(); ++c) fn(static_cast<int>(c), ranges[c].first, ranges[c].second);
    return;
  }
  std::vector<std::future<void>> futures;
  futures.reserve(ranges.size());
  for (size_t c = 0; c < ranges.size(); ++c) {
    const auto range = ranges[c];
    const int index = static_cast<int>(c);
    futures.push_back(pool.Submit([&fn, index, range]() { fn(index, range.first, range.second); }));
  }
  std::exception_ptr first_error;
  for (auto& f : futures) {
    try {
      f.get();
    } catch (...) {
      if (!first_error) first_error = std::current_exception();
    }
  }
  if (first_error) std::rethrow_exception(first_error);
}

void ParallelFor(ThreadPool& pool, int64_t begin, int64_t end, const std::function<void(int64_t)>& fn) {
  ParallelForChunks(pool, begin, end, 0, [&fn](int, int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) fn(i);
  });
}

}  // namespace twinlabel
