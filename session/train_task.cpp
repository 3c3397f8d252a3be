#include "session/train_task.h"

#include <cstdlib>

namespace twinlabel {

std::string DefaultTrainerPath() {
  if (const char* env = std::getenv("TWINLABEL_TRAINER"); env && *env) return env;
  return TWINLABEL_TRAINER_DEFAULT;
}

void TrainProgress::AddLine(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.push_back(line);
  if (lines_.size() > 2000) lines_.erase(lines_.begin(), lines_.begin() + 1000);
}

std::vector<std::string> TrainProgress::LastLines(size_t n) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const size_t first = lines_.size() > n ? lines_.size() - n : 0;
  return std::vector<std::string>(lines_.begin() + static_cast<std::ptrdiff_t>(first), lines_.end());
}

void TrainProgress::SetResult(TrainResult result) {
  std::lock_guard<std::mutex> lock(mutex_);
  result_ = std::move(result);
}

std::optional<TrainResult> TrainProgress::result() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return result_;
}

StatusOr<TrainTask> StartTrainTask(TaskManager& tasks, TrainOptions options) {
  if (options.trainer.empty()) options.trainer = DefaultTrainerPath();
  if (!options.Check())
    return Status::Error("training needs a project, an output folder, epochs >= 0 and at most one of hold-out "
                         "patient and LOPO");
  if (tasks.Running(kTrainTask)) return Status::Error("a training is already running (Jobs tab)");
  TrainTask task;
  task.progress = std::make_shared<TrainProgress>();
  task.handle = tasks.Launch(kTrainTask, [options, progress = task.progress](Job& job) -> Status {
    StatusOr<TrainResult> result = RunTraining(options, job, [&](const std::string& line) {
      progress->AddLine(line);
      job.SetStatusText(line);
    });
    if (!result.ok()) return job.IsCancelRequested() ? CancelledStatus() : result.status();
    progress->SetResult(*result);
    job.SetStatusText("done: report in " + options.out_dir + "/train_report.json");
    return Status::Ok();
  });
  return task;
}

}  // namespace twinlabel
