#pragma once
// The output file of one tracking shard (`twinlabel track --shard K/N --out-poses FILE`): a pose-track JSON
// (assets/pose_track.h) whose frames are the shard's computed poses, each with "source", "quality" (every figure the
// project stores), "state" and "q" (the stored unit quaternion [w, x, y, z], so that a merge stores the very same
// bits), and whose top level holds "gaps" and "track_shard": what the shard was made from (the project's and the
// sequence's identity, the settings digest, the keyframes with their exact poses) and its tasks with their
// signatures and arrivals. `poses merge` (labelling/track_merge.h) reads it back into the project.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "assets/pose_track.h"
#include "core/camera_model.h"
#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/shard_common.h"
#include "labelling/track_output.h"
#include "tracking/track_plan.h"

namespace twinlabel {

struct TrackShard {
  TrackShardIdentity identity;
  std::string project_path;  // where the project was when the shard was made (for messages only)
  CameraModel camera;        // the sequence's camera and frame rate (the pose-track header)
  double fps = 0.0;
  int64_t frame_count = 0;   // the video's frames when tracked
  std::string settings_digest;
  std::vector<PlanKeyframe> keyframes;  // every keyframe of the sequence, in frame order
  int shard_index = 0;                  // 0-based
  int shard_count = 1;
  // The frames the run could write (`track --from/--to`, inclusive); tasks overlapping it were tracked in full and
  // store their frames within it.
  int64_t from = 0;
  int64_t to = std::numeric_limits<int64_t>::max();
  int tasks_in_plan = 0;
  std::vector<TrackTaskOutput> tasks;  // in frame order, not overlapping
};

// Writes the shard file (atomically: a temporary file renamed).
[[nodiscard]] Status WriteTrackShard(const std::string& path, const TrackShard& shard);

// Reads a shard file back. A file that is not complete JSON (truncated), not a shard file, of an unknown version, or
// whose frames, gaps and tasks do not add up is refused with a message naming the file.
StatusOr<TrackShard> ReadTrackShard(const std::string& path);

// The pose track of any shard file (track or learned); a file that is not complete JSON is refused as truncated.
StatusOr<PoseTrack> ReadShardPoseTrack(const std::string& path);
// ReadTrackShard on a pose track already read from `path`.
StatusOr<TrackShard> ParseTrackShard(const std::string& path, const PoseTrack& track);

}  // namespace twinlabel
