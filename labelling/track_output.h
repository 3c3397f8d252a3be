#pragma once
// What one tracking task produced, ready to store: the poses, gaps and keyframe arrivals of the task's frames within
// the job's range, and the task's signature. The tracking job writes it into the project at once, or hands it to a
// shard file (labelling/track_shard.h) that `poses merge` writes later with the same function.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "labelling/project_store.h"
#include "tracking/track_plan.h"

namespace twinlabel {

struct TrackTaskOutput {
  TrackTask task;
  // Frames the task replaces, inclusive: its frames within the job's range.
  int64_t clear_first = 0;
  int64_t clear_last = -1;
  // The whole task was tracked: `signature` is stored so that a later run skips it.
  bool whole = true;
  std::string signature;  // TaskSignature of the task
  std::vector<FramePose> poses;       // ordered by frame, all within [clear_first, clear_last]
  std::vector<TrackArrival> arrivals; // interval tasks: where each direction reached the other keyframe
  std::vector<TrackGap> gaps;         // within [clear_first, clear_last]
};

// Replaces the task's computed poses (tracked, fused, interpolated) and gaps on [clear_first, clear_last] by the
// output's, writes its arrivals and, when whole, its signature; in one transaction (joining the caller's).
Status WriteTrackTaskOutput(ProjectStore& store, int64_t sequence_id, const TrackTaskOutput& output);

}  // namespace twinlabel
