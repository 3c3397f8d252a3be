#include "core/job.h"

#include <algorithm>
#include <exception>

namespace twinlabel {

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued: return "queued";
    case JobState::kRunning: return "running";
    case JobState::kDone: return "done";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
  }
  return "unknown";
}

Job::Job(std::string name) : name_(std::move(name)) {}

void Job::SetTotal(int64_t total) { total_.store(std::max<int64_t>(total, 0), std::memory_order_relaxed); }

void Job::Advance(int64_t n) { done_.fetch_add(n, std::memory_order_relaxed); }

void Job::SetProgress(double fraction) {
  if (!(fraction >= 0.0)) fraction = 0.0;  // NaN too
  fraction = std::min(fraction, 1.0);
  double current = fraction_.load(std::memory_order_relaxed);
  while (fraction > current && !fraction_.compare_exchange_weak(current, fraction, std::memory_order_relaxed)) {
  }
}

double Job::progress() const {
  const int64_t total = total_.load(std::memory_order_relaxed);
  if (total > 0) {
    const double f = static_cast<double>(done_.load(std::memory_order_relaxed)) / static_cast<double>(total);
    return std::clamp(f, 0.0, 1.0);
  }
  return fraction_.load(std::memory_order_relaxed);
}

void Job::SetStatusText(std::string text) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_text_ = std::move(text);
}

std::string Job::status_text() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_text_;
}

bool Job::IsFinished() const {
  const JobState s = state();
  return s == JobState::kDone || s == JobState::kFailed || s == JobState::kCancelled;
}

std::string Job::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

double Job::WallSeconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (start_ == Clock::time_point{}) return 0.0;
  const Clock::time_point end = end_ == Clock::time_point{} ? Clock::now() : end_;
  return std::chrono::duration<double>(end - start_).count();
}

void Job::MarkRunning() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    start_ = Clock::now();
    end_ = Clock::time_point{};
  }
  state_.store(JobState::kRunning, std::memory_order_release);
}

void Job::Finish(JobState state) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (start_ == Clock::time_point{}) start_ = Clock::now();
    end_ = Clock::now();
  }
  state_.store(state, std::memory_order_release);
}

void Job::MarkDone() {
  SetProgress(1.0);
  Finish(JobState::kDone);
}

void Job::MarkFailed(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    error_ = message;
  }
  Finish(JobState::kFailed);
}

void Job::MarkCancelled() { Finish(JobState::kCancelled); }

Status Job::Run(const std::function<Status(Job&)>& work) {
  MarkRunning();
  Status status;
  try {
    status = work(*this);
  } catch (const std::exception& e) {
    status = Status::Error(std::string("unexpected error: ") + e.what());
  } catch (...) {
    status = Status::Error("unexpected error (unknown exception)");
  }
  if (IsCancelRequested()) {
    MarkCancelled();
    return CancelledStatus();
  }
  if (status.ok()) {
    MarkDone();
  } else {
    MarkFailed(status.message());
  }
  return status;
}

Status CancelledStatus() { return Status::Error("cancelled"); }

}  // namespace twinlabel
