#pragma once
// A small fixed-size thread pool and a ParallelFor with deterministic chunking (the chunk bounds depend only on
// the range and the chunk count, never on timing), so per-chunk results combine the same way on every run.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace twinlabel {

class ThreadPool {
 public:
  // num_threads <= 0 uses DefaultThreads().
  explicit ThreadPool(int num_threads = 0);
  // Runs the tasks still queued, then joins the workers.
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // std::thread::hardware_concurrency(), at least 1.
  static int DefaultThreads();
  int NumThreads() const { return static_cast<int>(workers_.size()); }

  // Queues fn() and returns its future; an exception thrown by fn is rethrown by future::get().
  template <typename F>
  auto Submit(F&& fn) -> std::future<std::invoke_result_t<std::decay_t<F>>> {
    using R = std::invoke_result_t<std::decay_t<F>>;
    auto task = std::make_shared<std::packaged_task<R()>>(std::forward<F>(fn));
    std::future<R> future = task->get_future();
    Enqueue([task]() { (*task)(); });
    return future;
  }

  // Blocks until every queued task has finished.
  void Wait();
  // True on one of this pool's worker threads.
  bool IsWorkerThread() const;

 private:
  void Enqueue(std::function<void()> task);
  void WorkerLoop();

  std::vector<std::thread> workers_;
  std::deque<std::function<void()>> queue_;
  std::mutex mutex_;
  std::condition_variable task_available_;
  std::condition_variable idle_;
  int active_ = 0;
  bool stopping_ = false;
};

// Splits [begin, end) into num_chunks contiguous ranges whose sizes differ by at most one (the first ranges are
// the longer ones). Fewer ranges when the range is shorter than num_chunks; none when it is empty.
std::vector<std::pair<int64_t, int64_t>> ChunkRanges(int64_t begin, int64_t end, int num_chunks);

// Calls fn(chunk_index, chunk_begin, chunk_end) for each of ChunkRanges(begin, end, num_chunks) on the pool and
// waits. num_chunks <= 0 uses pool.NumThreads(). Called from a worker of the same pool, it runs inline (no
// deadlock). The first exception in chunk order is rethrown after all chunks ended.
void ParallelForChunks(ThreadPool& pool, int64_t begin, int64_t end, int num_chunks,
                       const std::function<void(int, int64_t, int64_t)>& fn);

// Calls fn(i) for every i in [begin, end), in pool.NumThreads() deterministic chunks.
void ParallelFor(ThreadPool& pool, int64_t begin, int64_t end, const std::function<void(int64_t)>& fn);

}  // namespace twinlabel
