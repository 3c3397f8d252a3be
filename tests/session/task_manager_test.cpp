// The task manager (session/task_manager.h): progress is visible while a task runs, cancel stops it, an exception
// becomes its error message, follow-ups run once on the owner's thread, and destroying the manager cancels and
// joins running tasks.
#include "session/task_manager.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <thread>

namespace twinlabel {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

template <typename Pred>
bool WaitFor(Pred pred, milliseconds limit = seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return true;
}

// Runs until cancelled; `reached` is set once it has reported half its progress.
Status WaitForCancel(Job& job, std::atomic<bool>* reached) {
  job.SetProgress(0.5);
  job.SetStatusText("half way");
  reached->store(true);
  while (!job.IsCancelRequested()) std::this_thread::sleep_for(milliseconds(1));
  return CancelledStatus();
}

TEST(TaskManager, ProgressAndStatusAreVisibleWhileATaskRuns) {
  TaskManager tasks;
  std::atomic<bool> reached{false}, release{false};
  int follow_ups = 0;
  std::thread::id follow_up_thread;
  const TaskHandle h = tasks.Launch(
      "count",
      [&](Job& job) {
        job.SetTotal(4);
        job.Advance(2);
        job.SetStatusText("2 of 4");
        reached = true;
        while (!release) std::this_thread::sleep_for(milliseconds(1));
        job.Advance(2);
        return Status::Ok();
      },
      [&] {
        ++follow_ups;
        follow_up_thread = std::this_thread::get_id();
      });
  ASSERT_TRUE(WaitFor([&] { return reached.load(); }));
  std::vector<TaskInfo> list = tasks.List();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].id, h.id);
  EXPECT_EQ(list[0].name, "count");
  EXPECT_EQ(list[0].state, JobState::kRunning);
  EXPECT_DOUBLE_EQ(list[0].progress, 0.5);
  EXPECT_EQ(list[0].message, "2 of 4");
  EXPECT_TRUE(tasks.Running("count"));
  EXPECT_TRUE(tasks.Busy());
  EXPECT_TRUE(tasks.RunFollowUps().empty());  // not finished: nothing to follow up
  release = true;
  ASSERT_TRUE(tasks.Wait(h.id, seconds(10)));
  EXPECT_FALSE(tasks.Running("count"));
  EXPECT_TRUE(tasks.Busy());  // finished, its follow-up not run yet
  const std::vector<TaskInfo> finished = tasks.RunFollowUps();
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_EQ(finished[0].state, JobState::kDone);
  EXPECT_DOUBLE_EQ(finished[0].progress, 1.0);
  EXPECT_EQ(follow_ups, 1);
  EXPECT_EQ(follow_up_thread, std::this_thread::get_id());
  EXPECT_TRUE(tasks.RunFollowUps().empty());  // once only
  EXPECT_EQ(follow_ups, 1);
  EXPECT_FALSE(tasks.Busy());
  tasks.ClearFinished();
  EXPECT_TRUE(tasks.List().empty());
}

TEST(TaskManager, CancelStopsATaskAndSkipsItsFollowUp) {
  TaskManager tasks;
  std::atomic<bool> reached{false};
  bool followed = false;
  const TaskHandle h =
      tasks.Launch("wait", [&](Job& job) { return WaitForCancel(job, &reached); }, [&] { followed = true; });
  ASSERT_TRUE(WaitFor([&] { return reached.load(); }));
  EXPECT_TRUE(tasks.Cancel(h.id));
  ASSERT_TRUE(tasks.Wait(h.id, seconds(10)));
  EXPECT_EQ(h.job->state(), JobState::kCancelled);
  EXPECT_FALSE(tasks.Cancel(h.id));   // finished
  EXPECT_FALSE(tasks.Cancel(h.id + 100));  // no such task
  const std::vector<TaskInfo> finished = tasks.RunFollowUps();
  ASSERT_EQ(finished.size(), 1u);
  EXPECT_EQ(finished[0].state, JobState::kCancelled);
  EXPECT_FALSE(followed);
}

TEST(TaskManager, AnExceptionBecomesTheTasksErrorMessage) {
  TaskManager tasks;
  bool followed = false;
  const TaskHandle thrower = tasks.Launch(
      "thrower", [](Job&) -> Status { throw std::runtime_error("disk full"); }, [&] { followed = true; });
  const TaskHandle failer =
      tasks.Launch("failer", [](Job&) { return Status::Error("no keyframes: add one first"); });
  ASSERT_TRUE(tasks.Wait(thrower.id, seconds(10)));
  ASSERT_TRUE(tasks.Wait(failer.id, seconds(10)));
  const std::vector<TaskInfo> finished = tasks.RunFollowUps();
  ASSERT_EQ(finished.size(), 2u);
  for (const TaskInfo& t : finished) EXPECT_EQ(t.state, JobState::kFailed) << t.name;
  EXPECT_NE(finished[0].message.find("disk full"), std::string::npos) << finished[0].message;
  EXPECT_EQ(finished[1].message, "no keyframes: add one first");
  EXPECT_FALSE(followed);
}

TEST(TaskManager, DestructionCancelsAndJoinsRunningTasks) {
  auto returned = std::make_shared<std::atomic<int>>(0);
  std::atomic<bool> reached{false};
  {
    TaskManager tasks;
    for (int i = 0; i < 3; ++i)
      tasks.Launch("until cancelled", [returned, &reached](Job& job) {
        Status s = WaitForCancel(job, &reached);
        std::this_thread::sleep_for(milliseconds(20));  // a worker that takes a moment to stop
        returned->fetch_add(1);
        return s;
      });
    ASSERT_TRUE(WaitFor([&] { return reached.load(); }));
  }
  // The destructor returned only after every task had (no thread left running, no std::terminate).
  EXPECT_EQ(returned->load(), 3);
}

}  // namespace
}  // namespace twinlabel
