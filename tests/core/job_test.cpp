#include "core/job.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <numeric>
#include <set>
#include <stdexcept>
#include <thread>

#include "core/log.h"
#include "core/result_queue.h"
#include "core/thread_pool.h"

namespace twinlabel {
namespace {

using namespace std::chrono_literals;

TEST(Job, StartsQueuedAndRunsToDone) {
  Job job("count");
  EXPECT_EQ(job.state(), JobState::kQueued);
  EXPECT_EQ(job.WallSeconds(), 0.0);
  const Status s = job.Run([](Job& j) {
    j.SetTotal(10);
    for (int i = 0; i < 10; ++i) j.Advance();
    j.SetStatusText("all ten");
    return Status::Ok();
  });
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(job.state(), JobState::kDone);
  EXPECT_TRUE(job.IsFinished());
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
  EXPECT_EQ(job.done(), 10);
  EXPECT_EQ(job.status_text(), "all ten");
  EXPECT_TRUE(job.error().empty());
  EXPECT_GE(job.WallSeconds(), 0.0);
  EXPECT_STREQ(JobStateName(job.state()), "done");
}

TEST(Job, ErrorStatusAndExceptionFail) {
  Job a;
  EXPECT_FALSE(a.Run([](Job&) { return Status::Error("no keyframes"); }).ok());
  EXPECT_EQ(a.state(), JobState::kFailed);
  EXPECT_EQ(a.error(), "no keyframes");

  Job b;
  const Status s = b.Run([](Job&) -> Status { throw std::runtime_error("boom"); });
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(b.state(), JobState::kFailed);
  EXPECT_NE(b.error().find("boom"), std::string::npos);
}

TEST(Job, ProgressFromFractionIsClampedAndMonotonic) {
  Job job;
  job.SetProgress(0.4);
  EXPECT_DOUBLE_EQ(job.progress(), 0.4);
  job.SetProgress(0.2);  // never backwards
  EXPECT_DOUBLE_EQ(job.progress(), 0.4);
  job.SetProgress(7.0);
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
  Job other;
  other.SetProgress(-1.0);
  EXPECT_DOUBLE_EQ(other.progress(), 0.0);
}

TEST(Job, CancelStopsWorkerOnAnotherThread) {
  Job job("endless");
  std::atomic<bool> started{false};
  Status outcome;
  std::thread worker([&]() {
    outcome = job.Run([&](Job& j) {
      started = true;
      while (!j.IsCancelRequested()) {
        j.Advance();
        std::this_thread::sleep_for(1ms);
      }
      return CancelledStatus();
    });
  });
  while (!started) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(job.state(), JobState::kRunning);
  std::this_thread::sleep_for(20ms);
  EXPECT_GT(job.WallSeconds(), 0.0);
  job.RequestCancel();
  worker.join();
  EXPECT_EQ(job.state(), JobState::kCancelled);
  EXPECT_FALSE(outcome.ok());
  EXPECT_GT(job.done(), 0);
  EXPECT_TRUE(job.error().empty());
  // The wall time is frozen once finished.
  const double wall = job.WallSeconds();
  std::this_thread::sleep_for(10ms);
  EXPECT_DOUBLE_EQ(job.WallSeconds(), wall);
}

TEST(Job, ProgressFromSeveralThreadsCountsEveryItem) {
  Job job;
  constexpr int kThreads = 4, kPerThread = 2500;
  job.SetTotal(kThreads * kPerThread);
  std::atomic<bool> reader_stop{false};
  std::atomic<bool> monotonic{true};
  std::thread reader([&]() {  // the UI thread polls while workers advance
    double last = 0.0;
    while (!reader_stop) {
      const double p = job.progress();
      if (p < last || p > 1.0) monotonic = false;
      last = p;
      (void)job.status_text();
    }
  });
  std::vector<std::thread> workers;
  for (int t = 0; t < kThreads; ++t)
    workers.emplace_back([&, t]() {
      for (int i = 0; i < kPerThread; ++i) {
        job.Advance();
        if (i % 500 == 0) job.SetStatusText("thread " + std::to_string(t));
      }
    });
  for (auto& w : workers) w.join();
  reader_stop = true;
  reader.join();
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(job.done(), kThreads * kPerThread);
  EXPECT_DOUBLE_EQ(job.progress(), 1.0);
}

TEST(ThreadPool, SubmitReturnsValuesAndExceptions) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.NumThreads(), 3);
  std::vector<std::future<int>> futures;
  for (int i = 0; i < 50; ++i) futures.push_back(pool.Submit([i]() { return i * i; }));
  for (int i = 0; i < 50; ++i) EXPECT_EQ(futures[i].get(), i * i);
  auto bad = pool.Submit([]() -> int { throw std::runtime_error("bad task"); });
  EXPECT_THROW(bad.get(), std::runtime_error);
  // The pool survives a throwing task.
  EXPECT_EQ(pool.Submit([]() { return 7; }).get(), 7);
}

TEST(ThreadPool, WaitAndDestructorFinishQueuedTasks) {
  std::atomic<int> count{0};
  {
    ThreadPool pool(2);
    for (int i = 0; i < 100; ++i) pool.Submit([&]() { count.fetch_add(1); });
    pool.Wait();
    EXPECT_EQ(count.load(), 100);
    for (int i = 0; i < 100; ++i) pool.Submit([&]() { count.fetch_add(1); });
  }
  EXPECT_EQ(count.load(), 200);
}

TEST(ThreadPool, ChunkRangesAreDeterministicAndCover) {
  const auto r = ChunkRanges(3, 13, 4);  // 10 items in 4 chunks: 3, 3, 2, 2
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0], (std::pair<int64_t, int64_t>(3, 6)));
  EXPECT_EQ(r[1], (std::pair<int64_t, int64_t>(6, 9)));
  EXPECT_EQ(r[2], (std::pair<int64_t, int64_t>(9, 11)));
  EXPECT_EQ(r[3], (std::pair<int64_t, int64_t>(11, 13)));
  EXPECT_EQ(ChunkRanges(0, 2, 8).size(), 2u);
  EXPECT_TRUE(ChunkRanges(5, 5, 4).empty());
  EXPECT_TRUE(ChunkRanges(5, 1, 4).empty());
  EXPECT_EQ(ChunkRanges(0, 9, 0).size(), 1u);
}

TEST(ThreadPool, ParallelForVisitsEachIndexOnce) {
  ThreadPool pool(4);
  std::vector<std::atomic<int>> hits(1000);
  ParallelFor(pool, 0, 1000, [&](int64_t i) { hits[i].fetch_add(1); });
  for (const auto& h : hits) EXPECT_EQ(h.load(), 1);
}

TEST(ThreadPool, ChunkedReductionIsBitwiseReproducible) {
  // Per-chunk floating-point partial sums combined in chunk order give the same bits whatever the pool size.
  std::vector<double> values(10007);
  for (size_t i = 0; i < values.size(); ++i) values[i] = 1.0 / (1.0 + static_cast<double>(i) * 0.37);
  auto sum_with = [&](int threads) {
    ThreadPool pool(threads);
    std::vector<double> partial(16, 0.0);
    ParallelForChunks(pool, 0, static_cast<int64_t>(values.size()), 16, [&](int c, int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i) partial[c] += values[i];
    });
    return std::accumulate(partial.begin(), partial.end(), 0.0);
  };
  const double one = sum_with(1);
  EXPECT_EQ(one, sum_with(2));
  EXPECT_EQ(one, sum_with(5));
  EXPECT_NEAR(one, std::accumulate(values.begin(), values.end(), 0.0), 1e-9);
}

TEST(ThreadPool, ParallelForRethrowsAndNestedCallsDoNotDeadlock) {
  ThreadPool pool(2);
  EXPECT_THROW(ParallelFor(pool, 0, 100,
                           [](int64_t i) {
                             if (i == 57) throw std::out_of_range("57");
                           }),
               std::out_of_range);
  std::atomic<int> inner{0};
  ParallelFor(pool, 0, 4, [&](int64_t) {
    EXPECT_TRUE(pool.IsWorkerThread());
    ParallelFor(pool, 0, 10, [&](int64_t) { inner.fetch_add(1); });
  });
  EXPECT_EQ(inner.load(), 40);
  EXPECT_FALSE(pool.IsWorkerThread());
}

TEST(ThreadPool, JobOnPoolWithCancelFromCaller) {
  ThreadPool pool(2);
  auto job = std::make_shared<Job>("tracking");
  ResultQueue<int> results;
  job->SetTotal(1000000);
  auto finished = pool.Submit([job, &results]() {
    return job->Run([&results](Job& j) {
      for (int frame = 0; frame < 1000000; ++frame) {
        if (j.IsCancelRequested()) return CancelledStatus();
        results.Push(frame);
        j.Advance();
        std::this_thread::sleep_for(50us);
      }
      return Status::Ok();
    });
  });
  while (job->done() < 20) std::this_thread::sleep_for(1ms);
  job->RequestCancel();
  const Status s = finished.get();
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(job->state(), JobState::kCancelled);
  EXPECT_LT(job->progress(), 1.0);
  const std::vector<int> drained = results.TryPopAll();
  EXPECT_EQ(static_cast<int64_t>(drained.size()), job->done());
  for (size_t i = 0; i < drained.size(); ++i) EXPECT_EQ(drained[i], static_cast<int>(i));
}

TEST(ResultQueue, ProducersPushUiDrainsWithoutLoss) {
  ResultQueue<std::pair<int, int>> queue;
  EXPECT_TRUE(queue.TryPopAll().empty());
  EXPECT_FALSE(queue.TryPop().has_value());
  constexpr int kProducers = 4, kEach = 5000;
  std::atomic<int> running{kProducers};
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p)
    producers.emplace_back([&, p]() {
      for (int i = 0; i < kEach; ++i) queue.Push({p, i});
      running.fetch_sub(1);
    });
  std::vector<std::pair<int, int>> all;
  int frames = 0;
  while (running.load() > 0 || !queue.Empty()) {  // the UI loop: drain once per "frame"
    auto batch = queue.TryPopAll();
    all.insert(all.end(), batch.begin(), batch.end());
    ++frames;
  }
  for (auto& t : producers) t.join();
  auto rest = queue.TryPopAll();
  all.insert(all.end(), rest.begin(), rest.end());
  ASSERT_EQ(all.size(), static_cast<size_t>(kProducers * kEach));
  // Per producer, order is kept and nothing is duplicated.
  std::vector<int> next(kProducers, 0);
  for (const auto& [p, i] : all) {
    EXPECT_EQ(i, next[p]);
    next[p] = i + 1;
  }
  EXPECT_GE(frames, 1);
}

TEST(ResultQueue, TryPopIsFifo) {
  ResultQueue<std::string> queue;
  queue.Push("a");
  queue.Push("b");
  EXPECT_EQ(queue.Size(), 2u);
  EXPECT_EQ(*queue.TryPop(), "a");
  EXPECT_EQ(*queue.TryPop(), "b");
  EXPECT_TRUE(queue.Empty());
}

TEST(Log, LevelsParseAndApply) {
  EXPECT_EQ(*ParseLogLevel("DEBUG"), spdlog::level::debug);
  EXPECT_EQ(*ParseLogLevel("warning"), spdlog::level::warn);
  EXPECT_EQ(*ParseLogLevel("off"), spdlog::level::off);
  EXPECT_FALSE(ParseLogLevel("loud").ok());
  EXPECT_EQ(Log().name(), "twinlabel");
  EXPECT_EQ(LogPtr().get(), spdlog::get("twinlabel").get());
  const auto before = LogLevel();
  ASSERT_TRUE(SetLogLevel("error").ok());
  EXPECT_EQ(LogLevel(), spdlog::level::err);
  EXPECT_FALSE(Log().should_log(spdlog::level::info));
  EXPECT_FALSE(SetLogLevel("nonsense").ok());
  EXPECT_EQ(LogLevel(), spdlog::level::err);
  SetLogLevel(before);
}

TEST(Log, LevelFromEnvironment) {
  const char* old = std::getenv("TWINLABEL_LOG");
  const std::string saved = old ? old : "";
  ::setenv("TWINLABEL_LOG", "trace", 1);
  EXPECT_EQ(*LogLevelFromEnvironment(), spdlog::level::trace);
  ::setenv("TWINLABEL_LOG", "chatty", 1);
  EXPECT_FALSE(LogLevelFromEnvironment().ok());
  ::unsetenv("TWINLABEL_LOG");
  EXPECT_EQ(*LogLevelFromEnvironment(), spdlog::level::info);
  if (old) ::setenv("TWINLABEL_LOG", saved.c_str(), 1);
}

}  // namespace
}  // namespace twinlabel
