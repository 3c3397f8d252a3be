#pragma once
// A pose network run over frames of one video, as `twinlabel register learned` and the workstation's Learned tab
// do it: decode, standardise, predict cam_from_twin, time each frame, and compare with the frame's label when the
// caller has one (tracking/pose_errors.h: translation at the twin's centroid mm, geodesic rotation deg, mean
// vertex distance mm). Stops at a Job's cancel.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "assets/video_source.h"
#include "core/job.h"
#include "core/twin.h"
#include "tracking/pose_errors.h"
#include "tracking/pose_network.h"
#include "tracking/pose_network_range.h"

namespace twinlabel {

// A frame's label to compare with: its pose and where it came from ("manual", "fused" ...).
struct PoseLabel {
  Rigid3 cam_from_twin;
  std::string source;
};

struct LearnedFrameResult {
  int64_t frame = -1;
  Rigid3 cam_from_twin;
  double ms = 0;                    // standardise + inference + post-processing (decode excluded)
  double decode_ms = 0;
  double orthonormality_error = 0;  // PoseNetworkPrediction::orthonormality_error
  TrainingRangeCheck range;         // whether the prediction lies within the model's training data
  std::optional<PoseError> error;   // against the frame's label, when there is one
  std::string label_source;
};

struct LearnedBatchResult {
  std::vector<LearnedFrameResult> frames;  // in the order asked for; only those done when cancelled
  bool cancelled = false;
  double wall_s = 0;                       // whole run including decoding
  double MeanMs() const;
  // Frames whose prediction lies outside the model's training data (TrainingRangeCheck::outside).
  int64_t FramesOutsideTrainingRange() const;
  // Means over the frames with a label (0 when none); count in `labelled`.
  PoseError MeanError(int64_t* labelled = nullptr) const;
  double FramesPerSecond() const { return wall_s > 0 ? static_cast<double>(frames.size()) / wall_s : 0.0; }
};

// Runs `network` on `frames` of `video` (camera = its calibration, with distortion). labels: per frame, optional.
// job (optional): total = frames, advanced per frame, cancel checked per frame (result.cancelled, no error).
// on_frame (optional) sees each result as it is made (the worker's thread). Fails on a decode or network error,
// naming the frame.
StatusOr<LearnedBatchResult> RunPoseNetworkBatch(PoseNetwork& network, VideoSource& video, const CameraModel& camera,
                                                 const PatientTwin& twin, const std::vector<int64_t>& frames,
                                                 const std::map<int64_t, PoseLabel>& labels, Job* job = nullptr,
                                                 const std::function<void(const LearnedFrameResult&)>& on_frame = {});

}  // namespace twinlabel
