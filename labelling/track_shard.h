#pragma once
// The output file of one tracking shard (`twinlabel track --shard K/N --out-poses FILE`): a pose-track JSON
// (assets/pose_track.h) whose frames are the shard's computed poses, each with "source", "quality" (every figure the
// project stores), "state" and "q" (the stored unit quaternion [w, x, y, z], so that a merge stores the very same
// bits), and whose top level holds "gaps" and "track_shard": what the shard was made from (the project's and the
// sequence's identity, the settings digest, the keyframes with their exact poses) and its tasks with their
// signatures and arrivals. `poses merge` (labelling/track_merge.h) reads it back into the project.
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera_model.h"
#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/track_output.h"
#include "tracking/track_plan.h"

namespace twinlabel {

// Which project and sequence a shard belongs to. A copy of the project file (on another machine) has the same
// identity; another project, even one made from the same files, does not (creation times in milliseconds).
struct TrackShardIdentity {
  std::string project_created_at;  // project setting "created_at"
  int64_t sequence_id = 0;
  std::string sequence_name;
  std::string sequence_created_at;
  bool operator==(const TrackShardIdentity& o) const {
    return project_created_at == o.project_created_at && sequence_id == o.sequence_id &&
           sequence_name == o.sequence_name && sequence_created_at == o.sequence_created_at;
  }
  bool operator!=(const TrackShardIdentity& o) const { return !(*this == o); }
};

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
  int tasks_in_plan = 0;
  std::vector<TrackTaskOutput> tasks;  // in frame order, not overlapping
};

// The identity of `sequence` in the open project.
StatusOr<TrackShardIdentity> ShardIdentityOf(const ProjectStore& store, const SequenceRecord& sequence);

// Writes the shard file (atomically: a temporary file renamed).
[[nodiscard]] Status WriteTrackShard(const std::string& path, const TrackShard& shard);

// Reads a shard file back. A file that is not complete JSON (truncated), not a shard file, of an unknown version, or
// whose frames, gaps and tasks do not add up is refused with a message naming the file.
StatusOr<TrackShard> ReadTrackShard(const std::string& path);

}  // namespace twinlabel
