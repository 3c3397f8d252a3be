#pragma once
// Runs the anomaly detectors on a stored sequence and stores the flags: open flags are replaced, reviewed ones
// (accepted, fixed, excluded) stay. Track disagreement and keyframe mismatch come from what tracking stored
// (the fused frames' disagreement, the track arrivals at keyframes).
//
// A reviewed flag keeps its identity across checks: a detection of the same type whose frames overlap it is that
// flag again. While the digest of the poses under it (labelling/review_digest.h) equals the one stored at the review,
// the review stands and no open duplicate is made; when they differ, the flag is re-opened, with the reason in its
// note and an audit row ("reopen_anomaly"). Detected frames outside every matching reviewed flag become new open
// flags. Reviewed flags no longer detected stay as they are (the expert's record).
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
  std::vector<AnomalyRecord> open;      // new open flags stored by this run (re-opened ones are in `reopened`)
  std::vector<AnomalyRecord> reopened;  // reviewed flags re-opened: the poses under them changed since the review
  int64_t reviewed_kept = 0;            // reviewed flags detected again over unchanged poses: the review stands
  int64_t reviewed_not_detected = 0;    // reviewed flags not detected any more: kept as they are
  // Reviewed flags from before reviews recorded a digest (kept, counted in reviewed_kept): the digest of the poses
  // now is recorded, so later changes re-open them.
  int64_t digests_recorded = 0;
  int64_t frames_checked = 0;
  FrameEvidenceReport evidence;         // the frame-content scan (when run) and carried-over content flags
};

// Pose detectors and frame evidence (labelling/frame_evidence.h); `evidence` says whether the video is decoded.
StatusOr<AnomalyCheckResult> RunAnomalyCheck(ProjectStore& store, const SequenceRecord& sequence,
                                             const FrameEvidenceOptions& evidence = {});

}  // namespace twinlabel
