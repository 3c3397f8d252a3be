#pragma once
// One owner for the workstation's background work (tracking, the scrub proxy, learned batches, registrations,
// shape fitting, training): each task is a core Job (progress, status text, cancel flag) run on its own thread.
// The Jobs tab lists the tasks, a follow-up runs on the owner's thread when a task is done (e.g. re-read the poses
// a track task wrote), and destroying the manager (app exit) cancels every task and joins its thread.
// Not for the latest-wins workers (session/latest_wins_worker.h), which serve a stream of replaceable requests.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/job.h"

namespace twinlabel {

using TaskId = uint64_t;

// What the Jobs tab shows of one task; a copy taken at one moment.
struct TaskInfo {
  TaskId id = 0;
  std::string name;
  JobState state = JobState::kQueued;
  double progress = 0;       // 0..1
  std::string message;       // the job's status text, or its error once it failed
  double wall_s = 0;         // seconds since it started (to the end once finished)
  bool cancel_requested = false;
  bool finish_handled = false;  // its follow-up ran (RunFollowUps saw it finished)
  // Done, failed or cancelled.
  bool finished() const {
    return state == JobState::kDone || state == JobState::kFailed || state == JobState::kCancelled;
  }
};

// A launched task: its id and its job (read progress or state, request cancel).
struct TaskHandle {
  TaskId id = 0;
  std::shared_ptr<Job> job;
};

class TaskManager {
 public:
  // The work of a task: runs on the task's thread, reports through the job, checks job.IsCancelRequested() and
  // returns CancelledStatus() when it stops early. An error Status or an exception fails the task with its message.
  using Work = std::function<Status(Job&)>;
  // Runs in RunFollowUps on the owner's thread, once, when the task ended as done (not failed or cancelled).
  using FollowUp = std::function<void()>;

  TaskManager() = default;
  // Cancels every task and joins its thread (follow-ups do not run).
  ~TaskManager();
  TaskManager(const TaskManager&) = delete;
  TaskManager& operator=(const TaskManager&) = delete;

  // Starts `work` on a new thread as the task `name`.
  TaskHandle Launch(const std::string& name, Work work, FollowUp on_done = {});
  // Every task, oldest first (finished ones stay until ClearFinished).
  std::vector<TaskInfo> List() const;
  // The task's job, or null when there is no such task.
  std::shared_ptr<Job> Find(TaskId id) const;
  // Asks the task to stop at its next check; false when there is no such task or it has finished.
  bool Cancel(TaskId id);
  void CancelAll();
  // True while a task of this name is queued or running.
  bool Running(const std::string& name) const;
  // True while any task is running or finished without its follow-up having run (a script's `wait jobs`).
  bool Busy() const;
  // For tasks that finished since the last call: joins the thread and runs the follow-up of those done. Returns
  // them (state and message), so that the owner can report failures.
  std::vector<TaskInfo> RunFollowUps();
  // Forgets finished tasks whose follow-up ran.
  void ClearFinished();
  // Blocks until the task finished or the timeout passed; true when it finished. For tests and the CLI.
  bool Wait(TaskId id, std::chrono::milliseconds timeout) const;
  // Cancels nothing; waits for every task to finish and joins the threads (follow-ups do not run).
  void JoinAll();

 private:
  struct Task {
    TaskId id = 0;
    std::shared_ptr<Job> job;
    std::thread thread;
    FollowUp on_done;
    bool finish_handled = false;
  };
  static TaskInfo Describe(const Task& task);

  mutable std::mutex mutex_;  // guards tasks_ and next_id_ (the jobs are thread-safe themselves)
  std::vector<std::unique_ptr<Task>> tasks_;
  TaskId next_id_ = 1;
};

}  // namespace twinlabel
