#pragma once
// `twinlabel train`: labelled projects -> a validated image -> pose network. Checks that every twin is registered
// to the shape prototype, exports each sequence in the regression format (supported frames only, one K_default),
// runs the Python trainer (tools/train/train_pose_net.py) as a child process per fold with progress and cancel,
// checks each ONNX model in OpenCV against PyTorch's reference outputs, and measures each held-out patient as the
// kidney study's Table 1 does (frames, translation, rotation, vertex error; tracking/pose_errors.h) with OpenCV on
// the patient's own video frames, beside the mean-pose baseline.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/job.h"
#include "labelling/evaluation.h"

namespace twinlabel {

struct TrainOptions {
  std::vector<std::string> projects;  // project files (.twinlabel); every sequence of each is used
  std::string out_dir;                // receives data/, folds/ or model/, train_report.json, table1.md
  std::string holdout;                // patient id held out (Table 1 for it); empty = none
  bool lopo = false;                  // leave-one-patient-out: one fold per patient
  int epochs = 30;
  std::string backbone = "small";     // trainer --backbone: small, resnet18, vit_b_16
  int size = 96;                      // export image size (S x S)
  int width = 32;                     // trainer --width of the small backbone
  int stride = 1;                     // trainer --stride: every N-th exported frame is trained on
  int threads = 1;                    // trainer torch threads
  int export_threads = 2;
  int seed = 1;
  std::string python = "/usr/bin/python3";  // Debian's python3-torch serves only this interpreter
  std::string trainer;                      // path of train_pose_net.py (required)
  std::vector<std::string> trainer_args;    // passed to the trainer verbatim (after the options above)
  bool Check() const;
};

// One held-out patient: a row of Table 1.
struct TrainFoldResult {
  std::string patient;
  std::string model;                    // the fold's pose_net.onnx
  std::vector<std::string> exports;     // the held-out export folders (one per sequence)
  int64_t frames = 0;
  ErrorStats translation_mm, rotation_deg, vertex_mm, origin_translation_mm;  // OpenCV on the video frames
  ErrorStats baseline_translation_mm, baseline_rotation_deg, baseline_vertex_mm;  // the card's mean pose
  int64_t frames_outside_training_range = 0;
  double reference_max_diff = 0;        // |OpenCV - PyTorch| on the reference images
  double pytorch_vertex_mm = 0;         // the trainer's own vertex error of the patient (exported images)
  double seconds = 0;                   // training + checks of this fold
};

struct TrainResult {
  std::vector<std::string> exports;      // every export folder
  std::vector<TrainFoldResult> folds;    // one per held-out patient (empty without --holdout / --lopo)
  std::string model;                     // without a held-out patient: the model trained on everything
  double model_reference_max_diff = 0;   // its |OpenCV - PyTorch|
  double seconds = 0;
};

// Runs the whole loop; `log` gets the trainer's lines and each step's summary (optional). Progress and cancel
// through `job` (cancel ends the running trainer). Fails with a message naming what to do: an unregistered twin
// (`register canonical`), missing trainer packages (`make train-deps`), an unknown --holdout patient, a sequence
// without supported labels, a trainer error (its last lines) or a model OpenCV does not reproduce.
StatusOr<TrainResult> RunTraining(const TrainOptions& options, Job& job,
                                  const std::function<void(const std::string&)>& log = {});

// Table 1: one markdown line per held-out patient (frames, translation mm, rotation deg, vertex mm mean +- sd,
// mean-pose vertex mm, ratio), then mean and std over the folds when there are two or more.
std::string TrainTable(const TrainResult& result);
nlohmann::json TrainResultToJson(const TrainResult& result);

}  // namespace twinlabel
