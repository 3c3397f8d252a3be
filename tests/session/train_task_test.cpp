// `twinlabel train` as a workstation task (session/train_task.h): the command's loop runs in the background and its
// failures are the task's message; incomplete options and a second training are refused before anything starts.
#include "session/train_task.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "tests/labelling/export_fixture.h"

namespace twinlabel {
namespace {

// Waits for the task and returns it as RunFollowUps reports it.
TaskInfo Finish(TaskManager& tasks, const TrainTask& task) {
  EXPECT_TRUE(tasks.Wait(task.handle.id, std::chrono::minutes(3)));
  for (const TaskInfo& t : tasks.RunFollowUps())
    if (t.id == task.handle.id) return t;
  ADD_FAILURE() << "the task was not followed up";
  return {};
}

TEST(TrainTask, TrainsTheProjectInTheBackgroundAsTheCommandDoes) {
  testing::SynthProject p = testing::MakeSynthProject("session_train", 6, 96, 80, 3);
  const std::string project = p.store->path();
  p.store.reset();
  TaskManager tasks;
  TrainOptions options;
  options.projects = {project};
  options.out_dir = (p.dir / "model").string();
  options.epochs = 1;
  options.size = 32;
  options.width = 4;
  // An unknown held-out patient fails the task with the command's message.
  options.holdout = "P9";
  StatusOr<TrainTask> task = StartTrainTask(tasks, options);
  ASSERT_TRUE(task.ok()) << task.status().message();
  TaskInfo info = Finish(tasks, *task);
  EXPECT_EQ(info.name, "train");
  EXPECT_EQ(info.state, JobState::kFailed);
  EXPECT_NE(info.message.find("--holdout P9: no such patient"), std::string::npos) << info.message;
  EXPECT_FALSE(task->progress->result().has_value());
  // The whole project: a model, the trainer's lines and full progress.
  options.holdout.clear();
  task = StartTrainTask(tasks, options);
  ASSERT_TRUE(task.ok()) << task.status().message();
  info = Finish(tasks, *task);
  if (info.state == JobState::kFailed && info.message.find("train-deps") != std::string::npos)
    GTEST_SKIP() << "the trainer's packages are not installed: " << info.message;
  ASSERT_EQ(info.state, JobState::kDone) << info.message;
  EXPECT_DOUBLE_EQ(info.progress, 1.0);
  const std::optional<TrainResult> result = task->progress->result();
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE(std::filesystem::is_regular_file(result->model)) << result->model;
  EXPECT_TRUE(result->folds.empty());
  EXPECT_FALSE(task->progress->LastLines(3).empty());
}

TEST(TrainTask, IncompleteOptionsAndASecondTrainingAreRefused) {
  TaskManager tasks;
  TrainOptions options;  // no project, no output folder
  StatusOr<TrainTask> task = StartTrainTask(tasks, options);
  ASSERT_FALSE(task.ok());
  EXPECT_NE(task.status().message().find("output folder"), std::string::npos) << task.status().message();
  EXPECT_TRUE(tasks.List().empty());
  // While a train task runs, another is refused.
  const TaskHandle running = tasks.Launch(kTrainTask, [](Job& job) {
    while (!job.IsCancelRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return CancelledStatus();
  });
  options.projects = {"p.twinlabel"};
  options.out_dir = "out";
  task = StartTrainTask(tasks, options);
  ASSERT_FALSE(task.ok());
  EXPECT_NE(task.status().message().find("already running"), std::string::npos) << task.status().message();
  EXPECT_EQ(tasks.List().size(), 1u);
  EXPECT_TRUE(tasks.Cancel(running.id));
}

}  // namespace
}  // namespace twinlabel
