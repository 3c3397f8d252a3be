#pragma once
// Frame evidence for the anomaly check: whether a frame's image can support a label. What each frame shows is
// measured by decoding the video in grey, in order (tracking/frame_content.h, the tracker's own measurement), and
// flagged without any pose: black, blank, exposure, blur, smoke, repeated frames, scene cuts. What tracking stored
// is flagged too: long runs of interpolated poses, the spans it gave no pose (track_gaps), low confidence.
#include <cstdint>
#include <string>
#include <vector>

#include "assets/video_source.h"
#include "core/job.h"
#include "labelling/anomaly_detection.h"
#include "labelling/project_store.h"
#include "tracking/frame_content.h"

namespace twinlabel {

// The content figures of every frame of a video, in decoded order.
struct VideoContentScan {
  std::vector<FrameContent> frames;
  std::vector<double> difference;  // FrameDifference to the previous frame (grey levels); difference[0] = 0
  double seconds = 0;              // wall time of the scan, decoding included
  double frames_per_second = 0;
};

// Decodes every frame of `video` in order and measures it (open the video grey, VideoOpenOptions::grey, to skip
// the colour conversion). Progress (frames) and cancel through `job`; a frame that fails to decode is an error
// naming it.
StatusOr<VideoContentScan> ScanVideoContent(VideoSource& video, const FrameContentOptions& options,
                                            Job* job = nullptr);

// Frame-content flags of a scan (the types IsFrameContentAnomaly accepts), one flag per run of consecutive frames
// of one type. One frame gets at most one of black, blank, overexposed, underexposed, smoke, blurred (in this order);
// duplicated_frames and scene_cut look at the previous frame and skip black or blank ones.
std::vector<AnomalyFlag> DetectFrameContentAnomalies(const VideoContentScan& scan, const AnomalyOptions& options);

// Pose-evidence flags over samples sorted by frame: runs of interpolated poses longer than interpolated_span_s at
// `fps` (25 when unknown), every tracking gap, runs of at least low_confidence_frames tracked (not interpolated)
// poses whose measured confidence is under low_confidence.
std::vector<AnomalyFlag> DetectPoseEvidenceAnomalies(const std::vector<PoseSample>& samples,
                                                     const std::vector<TrackGap>& gaps, double fps,
                                                     const AnomalyOptions& options);

struct FrameEvidenceOptions {
  bool measure_content = false;  // decode the video (the CLI's default; `check --no-video` and the GUI skip it)
  Job* job = nullptr;            // progress of the decoding scan
};

struct FrameEvidenceReport {
  bool content_measured = false;
  int64_t content_frames = 0;      // frames decoded and measured
  double content_seconds = 0;
  double content_frames_per_second = 0;
  int64_t content_flags_kept = 0;  // open frame-content flags carried over from an earlier check (not measured now)
};

// The frame-evidence flags of a stored sequence for the anomaly check: pose evidence always; frame content by
// decoding the sequence's video when options.measure_content (and then the setting ContentCheckSettingKey is
// written), else the open frame-content flags in `existing`, so a check without the video keeps them.
StatusOr<std::vector<AnomalyFlag>> DetectFrameEvidence(ProjectStore& store, const SequenceRecord& sequence,
                                                       const std::vector<PoseSample>& samples,
                                                       const std::vector<AnomalyRecord>& existing,
                                                       const AnomalyOptions& anomaly_options,
                                                       const FrameEvidenceOptions& options,
                                                       FrameEvidenceReport* report = nullptr);

// Project setting recording that a sequence's frames were content-checked: "check.content_frames.<sequence id>",
// holding the number of frames measured. Export warns when it is missing.
std::string ContentCheckSettingKey(int64_t sequence_id);

}  // namespace twinlabel
