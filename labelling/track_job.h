#pragma once
// The tracking job of a project: reads a sequence's keyframes from the store, propagates poses through the
// video between and around them (forward, backward, fused; see tracking/pose_propagation.h) and writes the
// per-frame poses with provenance and quality. Resumable and idempotent: a task whose keyframes and settings
// are unchanged since it was written is skipped; editing a keyframe re-tracks only its two neighbouring tasks.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/job.h"
#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/track_output.h"
#include "tracking/pose_propagation.h"
#include "tracking/track_plan.h"

namespace twinlabel {

struct TrackJobOptions {
  // Sequence name or id; empty = the project's only sequence.
  std::string sequence;
  // Frames that may be written (inclusive); tasks overlapping the range are tracked in full.
  int64_t from = 0;
  int64_t to = std::numeric_limits<int64_t>::max();
  // This run's shard (0-based) of shard_count: tasks are dealt round-robin in frame order.
  int shard_index = 0;
  int shard_count = 1;
  // Worker threads, each with its own video decoder.
  int threads = 1;
  // Re-track tasks even when their stored signature says they are up to date.
  bool force = false;
  // Longest run of frames (seconds of the sequence's video) that fusion may bridge by interpolation between two
  // tracked poses; it sets propagation.fusion.max_interpolated_frames from the sequence's frame rate. < 0: keep the
  // propagation options' frame count.
  double max_interpolation_s = 0.25;
  PropagationOptions propagation;
  // Keep each task's output in TrackJobResult::outputs instead of writing it into the project (shard files of
  // `track --out-poses`); the store is then only read and may be read-only.
  bool collect_outputs = false;
  bool Check() const;
};

// What one task did.
struct TrackTaskReport {
  TrackTask task;
  bool skipped = false;  // up to date
  bool failed = false;
  std::string message;   // failure, or why a direction stopped early
  int64_t frames_written = 0;
  int64_t frames_lost = 0;  // frames of the task left without a pose (its gaps)
  double seconds = 0.0;
};

struct TrackJobResult {
  int64_t sequence_id = 0;
  std::string sequence_name;
  int tasks_planned = 0;  // tasks of this shard
  int tasks_run = 0;
  int tasks_skipped = 0;
  int tasks_failed = 0;
  int64_t frames_written = 0;
  // Written poses by provenance: tracked_forward, tracked_backward, fused, interpolated.
  int64_t num_forward = 0, num_backward = 0, num_fused = 0, num_interpolated = 0;
  // Coverage of the run tasks' frames: posed by re-acquisition (the frame where the twin was found again), left
  // without a pose by reason (no content: black or blank; not found; unreached), and re-acquisition events.
  int64_t num_reacquired = 0;
  int64_t num_lost_no_content = 0, num_lost_not_found = 0, num_lost_unreached = 0;
  int64_t reacquisitions = 0;        // poses found again after a loss, over both directions
  int64_t reacquire_attempts = 0;    // view-database searches
  double reacquire_ms_per_attempt = 0.0;
  // Tracked poses reset onto a keyframe view's match (loop closure; stored as re-acquired, in num_reacquired).
  int64_t loop_closures = 0;
  double mean_confidence = 0.0;  // over written poses
  double seconds = 0.0;
  double frames_per_second = 0.0;  // video frames covered by the run tasks per wall second
  std::vector<TrackTaskReport> tasks;
  // What the run was made from: the keyframes, the video's frame count and the settings digest (TrackSettingsDigest
  // of the propagation options as the sequence's frame rate sets them), the plan's task count over the job's range.
  std::vector<PlanKeyframe> keyframes;
  int64_t frame_count = 0;
  std::string settings_digest;
  int tasks_in_plan = 0;
  // collect_outputs: the output of every task tracked without failure, in frame order.
  std::vector<TrackTaskOutput> outputs;
};

// The settings digest a tracking job with `options` uses on `sequence` (its frame rate sets the interpolation limit).
std::string TrackJobSettingsDigest(const TrackJobOptions& options, const SequenceRecord& sequence);

// Runs tracking on one sequence of an open project. Bad input (no keyframes, a keyframe outside the video,
// a keyframe whose twin projects outside the image, missing video or twin) fails before anything is written.
// Each task is written in its own transaction. `job`, when given, gets progress in frames and is checked for
// cancel. The result lists failed tasks; the Status fails only for bad input or a cancelled run.
StatusOr<TrackJobResult> RunTrackJob(ProjectStore& store, const TrackJobOptions& options, Job* job = nullptr);

// Settings key holding the signature of a task (see TaskSignature).
std::string TrackSignatureKey(int64_t sequence_id, const TrackTask& task);

}  // namespace twinlabel
