#include "session/task_manager.h"

#include <algorithm>

namespace twinlabel {

TaskManager::~TaskManager() {
  CancelAll();
  JoinAll();
}

TaskHandle TaskManager::Launch(const std::string& name, Work work, FollowUp on_done) {
  auto task = std::make_unique<Task>();
  task->job = std::make_shared<Job>(name);
  task->on_done = std::move(on_done);
  std::shared_ptr<Job> job = task->job;
  // The outcome stays in the job (state and error()); Job::Run turns an exception into a failure.
  task->thread = std::thread([job, work = std::move(work)] { (void)job->Run(work); });
  std::lock_guard<std::mutex> lock(mutex_);
  task->id = next_id_++;
  TaskHandle handle{task->id, job};
  tasks_.push_back(std::move(task));
  return handle;
}

TaskInfo TaskManager::Describe(const Task& task) {
  const Job& job = *task.job;
  TaskInfo info;
  info.id = task.id;
  info.name = job.name();
  info.state = job.state();
  info.progress = job.progress();
  info.message = info.state == JobState::kFailed ? job.error() : job.status_text();
  info.wall_s = job.WallSeconds();
  info.cancel_requested = job.IsCancelRequested();
  info.finish_handled = task.finish_handled;
  return info;
}

std::vector<TaskInfo> TaskManager::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TaskInfo> out;
  out.reserve(tasks_.size());
  for (const auto& t : tasks_) out.push_back(Describe(*t));
  return out;
}

std::shared_ptr<Job> TaskManager::Find(TaskId id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& t : tasks_)
    if (t->id == id) return t->job;
  return nullptr;
}

bool TaskManager::Cancel(TaskId id) {
  std::shared_ptr<Job> job = Find(id);
  if (!job || job->IsFinished()) return false;
  job->RequestCancel();
  return true;
}

void TaskManager::CancelAll() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& t : tasks_) t->job->RequestCancel();
}

bool TaskManager::Running(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::any_of(tasks_.begin(), tasks_.end(),
                     [&](const auto& t) { return t->job->name() == name && !t->job->IsFinished(); });
}

bool TaskManager::Busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::any_of(tasks_.begin(), tasks_.end(), [](const auto& t) { return !t->finish_handled; });
}

std::vector<TaskInfo> TaskManager::RunFollowUps() {
  // Collected under the lock, run outside it: a follow-up may launch a new task.
  std::vector<std::pair<TaskInfo, FollowUp>> finished;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& t : tasks_) {
      if (t->finish_handled || !t->job->IsFinished()) continue;
      if (t->thread.joinable()) t->thread.join();  // it has returned from Job::Run: a join does not wait long
      t->finish_handled = true;
      FollowUp follow_up = t->job->state() == JobState::kDone ? std::move(t->on_done) : FollowUp();
      t->on_done = nullptr;
      finished.emplace_back(Describe(*t), std::move(follow_up));
    }
  }
  std::vector<TaskInfo> out;
  for (auto& [info, follow_up] : finished) {
    if (follow_up) follow_up();
    out.push_back(std::move(info));
  }
  return out;
}

void TaskManager::ClearFinished() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::erase_if(tasks_, [](const std::unique_ptr<Task>& t) {
    if (!t->finish_handled) return false;
    if (t->thread.joinable()) t->thread.join();
    return true;
  });
}

bool TaskManager::Wait(TaskId id, std::chrono::milliseconds timeout) const {
  std::shared_ptr<Job> job = Find(id);
  if (!job) return false;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!job->IsFinished()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

void TaskManager::JoinAll() {
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& t : tasks_)
      if (t->thread.joinable()) threads.push_back(std::move(t->thread));
  }
  for (std::thread& t : threads) t.join();
}

}  // namespace twinlabel
