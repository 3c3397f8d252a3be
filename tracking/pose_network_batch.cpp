#include "tracking/pose_network_batch.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace twinlabel {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

double LearnedBatchResult::MeanMs() const {
  if (frames.empty()) return 0.0;
  double sum = 0;
  for (const LearnedFrameResult& f : frames) sum += f.ms;
  return sum / static_cast<double>(frames.size());
}

int64_t LearnedBatchResult::FramesOutsideTrainingRange() const {
  int64_t n = 0;
  for (const LearnedFrameResult& f : frames) n += f.range.outside ? 1 : 0;
  return n;
}

PoseError LearnedBatchResult::MeanError(int64_t* labelled) const {
  PoseError mean;
  int64_t n = 0;
  for (const LearnedFrameResult& f : frames) {
    if (!f.error) continue;
    mean.translation_mm += f.error->translation_mm;
    mean.rotation_deg += f.error->rotation_deg;
    mean.vertex_mm += f.error->vertex_mm;
    mean.origin_translation_mm += f.error->origin_translation_mm;
    ++n;
  }
  if (n) {
    mean.translation_mm /= static_cast<double>(n);
    mean.rotation_deg /= static_cast<double>(n);
    mean.vertex_mm /= static_cast<double>(n);
    mean.origin_translation_mm /= static_cast<double>(n);
  }
  if (labelled) *labelled = n;
  return mean;
}

StatusOr<LearnedBatchResult> RunPoseNetworkBatch(PoseNetwork& network, VideoSource& video, const CameraModel& camera,
                                                 const PatientTwin& twin, const std::vector<int64_t>& frames,
                                                 const std::map<int64_t, PoseLabel>& labels, Job* job,
                                                 const std::function<void(const LearnedFrameResult&)>& on_frame) {
  auto standardiser = network.MakeStandardiser(camera);
  if (!standardiser.ok()) return standardiser.status();
  const PoseErrorReference reference = MakePoseErrorReference(twin);
  LearnedBatchResult result;
  result.frames.reserve(frames.size());
  if (job) job->SetTotal(static_cast<int64_t>(frames.size()));
  const auto start = std::chrono::steady_clock::now();
  for (int64_t f : frames) {
    if (job && job->IsCancelRequested()) {
      result.cancelled = true;
      break;
    }
    LearnedFrameResult r;
    r.frame = f;
    auto t0 = std::chrono::steady_clock::now();
    auto image = video.Frame(f);
    if (!image.ok()) return image.status().WithContext("frame " + std::to_string(f));
    r.decode_ms = MsSince(t0);
    t0 = std::chrono::steady_clock::now();
    auto p = network.PredictFrame(*standardiser, *image, twin.prototype_from_twin);
    r.ms = MsSince(t0);
    if (!p.ok()) return p.status().WithContext("frame " + std::to_string(f));
    r.cam_from_twin = p->cam_from_twin;
    r.orthonormality_error = p->orthonormality_error;
    r.range = CheckTrainingRange(network.card(), *p);
    if (auto label = labels.find(f); label != labels.end()) {
      r.error = ComparePoses(reference, r.cam_from_twin, label->second.cam_from_twin);
      r.label_source = label->second.source;
    }
    if (on_frame) on_frame(r);
    result.frames.push_back(std::move(r));
    if (job) {
      job->Advance();
      if (result.frames.size() % 16 == 0 || result.frames.size() == frames.size())
        job->SetStatusText("frame " + std::to_string(result.frames.size()) + " / " + std::to_string(frames.size()));
    }
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace twinlabel
