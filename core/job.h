#pragma once
// Long-running work with progress, status text and cooperative cancel (Tracy's LoadProgress, COLMAP's
// check-if-stopped). A Job is shared between the worker that runs it and the UI that shows it; workers never touch
// the UI, the UI only reads the job.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "core/status.h"

namespace twinlabel {

enum class JobState { kQueued, kRunning, kDone, kFailed, kCancelled };

// "queued", "running", "done", "failed" or "cancelled".
const char* JobStateName(JobState state);

// Progress (0..1, from done/total counts or set directly), status text, cancel flag, final state, error message
// and wall time of one piece of work. All members are safe to call from any thread.
class Job {
 public:
  explicit Job(std::string name = "");
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  const std::string& name() const { return name_; }

  // Sets the number of work items; progress becomes done/total. total <= 0 switches back to SetProgress.
  void SetTotal(int64_t total);
  // Adds n finished items (thread-safe; several workers may advance one job).
  void Advance(int64_t n = 1);
  // Progress for jobs without item counts, clamped to [0, 1]; progress never goes backwards.
  void SetProgress(double fraction);
  // Progress in [0, 1]: done/total when a total is set, otherwise the last SetProgress value.
  double progress() const;
  int64_t done() const { return done_.load(std::memory_order_relaxed); }
  int64_t total() const { return total_.load(std::memory_order_relaxed); }

  // A short human line, e.g. "frame 120 / 300".
  void SetStatusText(std::string text);
  std::string status_text() const;

  // Asks the worker to stop at its next check; the job ends as kCancelled.
  void RequestCancel() { cancel_.store(true, std::memory_order_relaxed); }
  bool IsCancelRequested() const { return cancel_.load(std::memory_order_relaxed); }

  JobState state() const { return state_.load(std::memory_order_acquire); }
  // True in the final states done, failed and cancelled.
  bool IsFinished() const;
  // The failure message (empty unless kFailed).
  std::string error() const;
  // Seconds from MarkRunning to the end (or to now while running); 0 while queued.
  double WallSeconds() const;

  // State transitions for code that drives the job by hand; Run() uses them.
  void MarkRunning();
  void MarkDone();
  void MarkFailed(const std::string& message);
  void MarkCancelled();

  // Runs work(*this) on the calling thread: kRunning, then kDone on an ok Status, kFailed with the message on an
  // error Status or an exception, kCancelled when a cancel was requested. Returns the final Status.
  Status Run(const std::function<Status(Job&)>& work);

 private:
  using Clock = std::chrono::steady_clock;
  void Finish(JobState state);

  const std::string name_;
  std::atomic<int64_t> done_{0};
  std::atomic<int64_t> total_{0};
  std::atomic<double> fraction_{0.0};
  std::atomic<bool> cancel_{false};
  std::atomic<JobState> state_{JobState::kQueued};
  mutable std::mutex mutex_;  // guards the strings and times below
  std::string status_text_;
  std::string error_;
  Clock::time_point start_{};
  Clock::time_point end_{};
};

// The Status a worker returns when it noticed a cancel request.
Status CancelledStatus();

}  // namespace twinlabel
