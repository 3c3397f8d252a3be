#pragma once
// The Learned tab's logic, without ImGui or GL (tested like library code): a pose network loaded from an ONNX
// file and its card, a live preview that runs it on the current frame in a background worker where the latest
// requested frame wins (requests made while it is busy replace each other, nothing queues up), results shown
// through the pose preview (session/pose_preview.h), and a batch job over the sequence (tracking/pose_network_batch.h)
// that stores registered_learned poses only when asked and puts its errors against the labels on the pose plots.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "session/latest_wins_worker.h"
#include "session/workspace.h"
#include "tracking/pose_network_batch.h"
#include "tracking/pose_network_range.h"

namespace twinlabel {

class Session;
struct Workspace;

// One live-preview prediction (the worker's thread makes it; the UI shows it).
struct LearnedPreviewResult {
  Rigid3 cam_from_twin;
  double decode_ms = 0;
  double ms = 0;  // standardise + inference + post-processing
  double orthonormality_error = 0;
  TrainingRangeCheck range;  // whether the prediction lies within the model's training data, as `register learned`
                             // checks it (tracking/pose_network_range.h)
  std::string error;  // empty when it worked
  std::chrono::steady_clock::time_point finished_at;  // when the worker had it
};

// The Learned tab's state for one window (Workspace::learned).
struct LearnedState {
  std::string model_path, card_path;  // as loaded
  std::string model_message;          // the card's summary, or why loading failed
  std::shared_ptr<PoseNetwork> network;  // for the live worker only (PoseNetwork::Run is not thread-safe)
  bool live = false;
  std::unique_ptr<LatestWinsWorker<LearnedPreviewResult>> worker;
  const VideoSource* worker_video = nullptr;  // what the worker was made for (remade when these change)
  const PoseNetwork* worker_network = nullptr;
  int64_t worker_sequence_id = 0;
  int64_t requested_frame = -1;
  uint64_t requested_id = 0;
  std::chrono::steady_clock::time_point requested_at;
  double last_latency_ms = 0;  // request -> result ready (queue wait + decode + network), worker's clock
  std::optional<LearnedPreviewResult> last;
  int64_t last_frame = -1;
  uint64_t previews_shown = 0;
  // Batch over the sequence.
  int batch_stride = 1;
  bool batch_write = false;
  std::shared_ptr<const LearnedBatchResult> batch;  // the last finished batch
  int64_t batch_sequence_id = 0;
  bool batch_written = false;
};

// The window's Learned state (made on first use).
LearnedState& Learned(Workspace& app);
// Loads model + card (card empty: DefaultCardPath); on failure the message says why and the old model is kept.
Status LoadLearnedModel(Workspace& app, const std::string& model_path, const std::string& card_path = "");
// Once per UI frame: with live on, asks the worker for the session's current frame when it changed, and shows a
// finished prediction for the current frame as the pose preview (owner "learned", provenance registered_learned),
// unless another registration's preview of this frame is showing. Turning live off clears the learned preview.
void PumpLearnedPreview(Workspace& app);
// The labels a prediction is compared with, as `register learned` takes them: the keyframe of a frame, else its
// stored pose unless that is itself registered_learned.
std::map<int64_t, PoseLabel> SessionLabels(const Session& session);

struct LearnedBatchOptions {
  int64_t stride = 1;  // every stride-th frame of the sequence
  bool write = false;  // store the poses as registered_learned frame poses (`register learned --write`)
};
// Starts the batch job (Jobs tab: progress, cancel) with its own network, video and project connection. When it
// is done: the result is kept in Learned(app).batch, its errors against the labels become plot series, and the
// session re-reads its poses when they were written. Refused without a model or while one runs.
void StartLearnedBatchJob(Workspace& app, const LearnedBatchOptions& options);
inline constexpr const char* kLearnedBatchJob = "learned batch";
// Puts translation (mm) and rotation (deg) errors of a batch's labelled frames on the pose plots (owner
// "learned"), replacing earlier learned series.
void SetLearnedErrorSeries(Workspace& app, const LearnedBatchResult& batch, int64_t sequence_id);

}  // namespace twinlabel
