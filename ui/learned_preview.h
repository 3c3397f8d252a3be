#pragma once
// The Learned tab's logic, without ImGui or GL (tested like library code): a pose network loaded from an ONNX
// file and its card, a live preview that runs it on the current frame in a background worker where the latest
// requested frame wins (requests made while it is busy replace each other, nothing queues up), results shown
// through the pose preview (ui/pose_preview.h), and a batch job over the sequence (tracking/pose_network_batch.h)
// that stores registered_learned poses only when asked and puts its errors against the labels on the pose plots.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "tracking/pose_network_batch.h"

namespace twinlabel::ui {

struct AppState;
class Session;

// One worker thread that runs `fn(key)` for the most recent request only: a request made while the worker is
// busy replaces any request not started yet (counted in dropped()); Poll gives the newest finished result.
template <typename Result>
class LatestWinsWorker {
 public:
  using Fn = std::function<Result(int64_t key)>;
  explicit LatestWinsWorker(Fn fn) : fn_(std::move(fn)), thread_([this] { Loop(); }) {}
  ~LatestWinsWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  LatestWinsWorker(const LatestWinsWorker&) = delete;
  LatestWinsWorker& operator=(const LatestWinsWorker&) = delete;

  // Asks for `key`; returns the request id (increasing). Never blocks on the work.
  uint64_t Request(int64_t key) {
    uint64_t id;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (pending_) ++dropped_;
      id = next_id_++;
      pending_ = std::make_pair(key, id);
    }
    wake_.notify_one();
    return id;
  }
  // The newest finished result not yet polled, with its key and request id.
  struct Done {
    int64_t key = -1;
    uint64_t request_id = 0;
    Result result;
  };
  std::optional<Done> Poll() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<Done> out;
    out.swap(done_);
    return out;
  }
  bool Busy() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return working_ || pending_.has_value();
  }
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  uint64_t completed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return completed_;
  }

 private:
  void Loop() {
    for (;;) {
      std::pair<int64_t, uint64_t> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || pending_.has_value(); });
        if (stop_) return;
        job = *pending_;
        pending_.reset();
        working_ = true;
      }
      Done d{job.first, job.second, fn_(job.first)};
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = std::move(d);
      working_ = false;
      ++completed_;
    }
  }
  Fn fn_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<std::pair<int64_t, uint64_t>> pending_;
  std::optional<Done> done_;
  bool working_ = false, stop_ = false;
  uint64_t next_id_ = 1, dropped_ = 0, completed_ = 0;
  std::thread thread_;  // last: started after the members it uses
};

// One live-preview prediction (the worker's thread makes it; the UI shows it).
struct LearnedPreviewResult {
  Rigid3 cam_from_twin;
  double decode_ms = 0;
  double ms = 0;  // standardise + inference + post-processing
  double orthonormality_error = 0;
  std::string error;  // empty when it worked
  std::chrono::steady_clock::time_point finished_at;  // when the worker had it
};

// The Learned tab's state for one window (AppState::learned).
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
LearnedState& Learned(AppState& app);
// Loads model + card (card empty: DefaultCardPath); on failure the message says why and the old model is kept.
Status LoadLearnedModel(AppState& app, const std::string& model_path, const std::string& card_path = "");
// Once per UI frame: with live on, asks the worker for the session's current frame when it changed, and shows a
// finished prediction for the current frame as the pose preview (owner "learned", provenance registered_learned),
// unless another registration's preview of this frame is showing. Turning live off clears the learned preview.
void PumpLearnedPreview(AppState& app);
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
void StartLearnedBatchJob(AppState& app, const LearnedBatchOptions& options);
inline constexpr const char* kLearnedBatchJob = "learned batch";
// Puts translation (mm) and rotation (deg) errors of a batch's labelled frames on the pose plots (owner
// "learned"), replacing earlier learned series.
void SetLearnedErrorSeries(AppState& app, const LearnedBatchResult& batch, int64_t sequence_id);

}  // namespace twinlabel::ui
