// twinlabel train PROJECTS... --out MODEL_DIR [--holdout PATIENT | --lopo] [--epochs N] [--backbone B]: labelled
// projects -> exported datasets -> the Python trainer (child process) -> ONNX checked in OpenCV -> Table 1.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/progress.h"
#include "labelling/train_pipeline.h"
#include "session/train_task.h"

namespace twinlabel::app {
namespace {

struct TrainArgs {
  TrainOptions options;
  bool json = false;
  bool verbose = false;
};

// Ctrl+C asks the running job to stop (the trainer is ended and nothing half-written is kept as a result).
std::atomic<Job*> g_train_job{nullptr};
extern "C" void OnTrainInterrupt(int) {
  if (Job* job = g_train_job.load()) job->RequestCancel();
}

int RunTrain(TrainArgs a) {
  if (a.options.trainer.empty()) a.options.trainer = DefaultTrainerPath();
  if (!a.options.Check()) {
    std::cerr << "twinlabel train: give PROJECTS and --out, at most one of --holdout and --lopo, --epochs >= 0, "
                 "--size 16-1024, --width >= 2, --stride >= 1\n";
    return kExitUsage;
  }
  Job job("train");
  g_train_job = &job;
  auto previous = std::signal(SIGINT, OnTrainInterrupt);
  StatusOr<TrainResult> result = Status::Error("training did not run");
  {
    ProgressPrinter progress(job, "train");
    const bool verbose = a.verbose;
    result = RunTraining(a.options, job, [verbose](const std::string& line) {
      // The trainer's per-epoch lines only with --verbose; every step's summary always.
      if (verbose || line.rfind("epoch ", 0) != 0) std::fprintf(stderr, "  %s\n", line.c_str());
    });
  }
  std::signal(SIGINT, previous);
  g_train_job = nullptr;
  if (!result.ok()) {
    if (job.IsCancelRequested()) return Fail("training cancelled (Ctrl+C); the trainer was stopped");
    return Fail(result.status());
  }
  if (a.json) {
    PrintJson(TrainResultToJson(*result));
    return kExitOk;
  }
  if (!result->model.empty())
    std::printf("model: %s (OpenCV = PyTorch within %.2g)\n", result->model.c_str(), result->model_reference_max_diff);
  for (const TrainFoldResult& f : result->folds)
    std::printf("fold %s: model %s (OpenCV = PyTorch within %.2g)\n", f.patient.c_str(), f.model.c_str(),
                f.reference_max_diff);
  std::printf("\n%s", TrainTable(*result).c_str());
  for (const TrainFoldResult& f : result->folds)
    if (f.frames_outside_training_range > 0)
      std::printf("note: %lld frames of %s lie outside the training data (see register learned)\n",
                  static_cast<long long>(f.frames_outside_training_range), f.patient.c_str());
  std::printf("errors as docs/metrics.md defines them; report in %s/train_report.json (%.0f s)\n",
              a.options.out_dir.c_str(), result->seconds);
  return kExitOk;
}

}  // namespace

void SetupTrain(CLI::App& command, Runner& run) {
  auto a = std::make_shared<TrainArgs>();
  TrainOptions& o = a->options;
  command.add_option("PROJECTS", o.projects, "labelled projects (.twinlabel); every sequence is used, one patient "
                                              "per patient id")
      ->required();
  command.add_option("--out", o.out_dir, "output folder: data/ (exports), folds/PATIENT/ or model/, table1.md, "
                                         "train_report.json")
      ->required();
  auto* holdout = command.add_option("--holdout", o.holdout, "patient id to hold out and report (Table 1)");
  command.add_flag("--lopo", o.lopo, "leave-one-patient-out: one model per patient, Table 1 with mean +- std")
      ->excludes(holdout);
  command.add_option("--epochs", o.epochs, "training epochs")->capture_default_str();
  command.add_option("--backbone", o.backbone, "small (torch only), resnet18 or vit_b_16 (python3-torchvision)")
      ->capture_default_str();
  command.add_option("--size", o.size, "exported image size S (S x S)")->capture_default_str();
  command.add_option("--width", o.width, "width of the small backbone")->capture_default_str();
  command.add_option("--stride", o.stride, "train on every N-th exported frame")->capture_default_str();
  command.add_option("--threads", o.threads, "torch threads of the trainer")->capture_default_str();
  command.add_option("--seed", o.seed, "training seed")->capture_default_str();
  command.add_option("--python", o.python, "Python interpreter (Debian's python3-torch serves /usr/bin/python3)")
      ->capture_default_str();
  command.add_option("--trainer", o.trainer, "train_pose_net.py (default: $TWINLABEL_TRAINER, else this tree's "
                                             "tools/train/train_pose_net.py)");
  command.add_option("--trainer-arg", o.trainer_args, "extra argument for the trainer (repeat; e.g. "
                                                      "--trainer-arg=--jpeg-prob --trainer-arg=0.3)");
  command.add_flag("--verbose", a->verbose, "print the trainer's per-epoch lines");
  command.add_flag("--json", a->json, "print the report as one JSON document");
  run = [a] { return RunTrain(*a); };
}

}  // namespace twinlabel::app
