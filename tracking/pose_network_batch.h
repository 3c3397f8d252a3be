#pragma once
// A pose network run over frames of one video, as `twinlabel register learned` and the workstation's Learned tab
// do it: decode, standardise, predict cam_from_twin, time each frame, and compare with the frame's label when the
// caller has one (translation mm, rotation deg, mean parenchyma vertex distance mm). Stops at a Job's cancel.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "assets/video_source.h"
#include "core/job.h"
#include "core/twin.h"
#include "tracking/pose_network.h"

namespace twinlabel {

// Distance of a predicted pose to a label, both cam_from_twin.
struct PoseError {
  double translation_mm = 0;  // |t_pred - t_label|
  double rotation_deg = 0;    // angle of R_pred * R_label^T
  double vertex_mm = 0;       // mean distance of the parenchyma's vertices (every 8th) under the two poses
};

// Mean distance (mm) of the twin's parenchyma vertices (every `step`-th; all structures' first when there is no
// parenchyma) under two poses. The figure `register learned` calls vertex_error_mm.
double MeanVertexDistanceMm(const PatientTwin& twin, const Rigid3& a, const Rigid3& b, size_t step = 8);
PoseError ComparePoses(const PatientTwin& twin, const Rigid3& predicted, const Rigid3& label);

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
  std::optional<PoseError> error;   // against the frame's label, when there is one
  std::string label_source;
};

struct LearnedBatchResult {
  std::vector<LearnedFrameResult> frames;  // in the order asked for; only those done when cancelled
  bool cancelled = false;
  double wall_s = 0;                       // whole run including decoding
  double MeanMs() const;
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
