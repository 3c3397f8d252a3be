#pragma once
// `twinlabel train` as a background task of the workstation (the Jobs tab's Train form): the same headless loop
// (labelling/train_pipeline.h: checks, exports, the Python trainer as a child process, ONNX checks, Table 1) run
// through the task manager with progress and cancel (cancel ends the running trainer).
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "labelling/train_pipeline.h"
#include "session/task_manager.h"

namespace twinlabel {

inline constexpr const char* kTrainTask = "train";

// The trainer `twinlabel train` runs by default: $TWINLABEL_TRAINER, else this tree's tools/train/train_pose_net.py.
std::string DefaultTrainerPath();

// What a train task has said and, once done, its result. Written by the task's thread, read by the UI.
class TrainProgress {
 public:
  void AddLine(const std::string& line);
  // The last `n` lines (the trainer's epochs and each step's summary), oldest first.
  std::vector<std::string> LastLines(size_t n) const;
  void SetResult(TrainResult result);
  std::optional<TrainResult> result() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> lines_;
  std::optional<TrainResult> result_;
};

struct TrainTask {
  TaskHandle handle;
  std::shared_ptr<TrainProgress> progress;
};

// Starts the training of `options` (trainer empty: DefaultTrainerPath) as the task "train". Refused, saying why,
// when the options are incomplete or a train task is running already.
StatusOr<TrainTask> StartTrainTask(TaskManager& tasks, TrainOptions options);

}  // namespace twinlabel
