#pragma once
// Runs the anomaly detectors on a stored sequence and stores the flags: open flags are replaced, reviewed ones
// (accepted, fixed, excluded) stay. Track disagreement and keyframe mismatch come from what tracking stored
// (the fused frames' disagreement, the track arrivals at keyframes).
#include <vector>

#include "labelling/anomaly_detection.h"
#include "labelling/frame_evidence.h"
#include "labelling/project_store.h"

namespace twinlabel {

// Thresholds: the defaults of AnomalyOptions, overridden by project settings "anomaly.<field>" (e.g.
// "anomaly.translation_cap_mm" = "20"). Unknown or malformed settings are an error naming the key.
StatusOr<AnomalyOptions> AnomalyOptionsFromSettings(const ProjectStore& store);

// The pose samples of a sequence: keyframes (is_keyframe, with the arrivals of the tracks from their current
// neighbouring keyframes) and stored per-frame poses (is_tracked when computed by tracking), one per frame,
// keyframes winning.
StatusOr<std::vector<PoseSample>> LoadPoseSamples(const ProjectStore& store, const SequenceRecord& sequence);

struct AnomalyCheckResult {
  std::vector<AnomalyRecord> open;      // flags stored as open by this run
  int64_t reviewed_kept = 0;            // reviewed flags left untouched
  int64_t frames_checked = 0;
  FrameEvidenceReport evidence;         // the frame-content scan (when run) and carried-over content flags
};

// Pose detectors and frame evidence (labelling/frame_evidence.h); `evidence` says whether the video is decoded.
StatusOr<AnomalyCheckResult> RunAnomalyCheck(ProjectStore& store, const SequenceRecord& sequence,
                                             const FrameEvidenceOptions& evidence = {});

}  // namespace twinlabel
