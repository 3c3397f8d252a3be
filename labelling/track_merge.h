#pragma once
// The tracking half of `twinlabel poses merge` (labelling/shard_merge.h): checks a shard file of `track --shard K/N
// --out-poses FILE` (labelling/track_shard.h) against the project, and writes its tasks with the function the
// tracking job stores a task with. A file from another project, or made from other keyframes, video length or
// tracking settings than the project and this build hold now is refused with a message naming it. A task already
// stored with the same signature, or a part of a task (`--from/--to`) whose stored poses, gaps and arrivals are
// already the file's, is left as it is, so merging the same files twice changes nothing.
#include <cstdint>
#include <set>
#include <string>
#include <utility>

#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/track_job.h"
#include "labelling/track_shard.h"

namespace twinlabel {

// Checks `shard` (read from `path`) against `store` and the tracking `settings` (those a `twinlabel track` run would
// use now); sets `sequence` to its sequence.
Status CheckTrackShard(const ProjectStore& store, const TrackJobOptions& settings, const std::string& path,
                       const TrackShard& shard, SequenceRecord* sequence);

struct TrackShardWrite {
  int tasks_written = 0;
  int tasks_up_to_date = 0;
  int64_t frames_written = 0;
};

// Writes the checked shard's tasks into `sequence_id` (within the caller's transaction). `written` holds the
// (sequence, first frame) of the tasks this merge wrote already: a task given twice is written once.
StatusOr<TrackShardWrite> WriteTrackShardTasks(ProjectStore& store, int64_t sequence_id, const TrackShard& shard,
                                               std::set<std::pair<int64_t, int64_t>>* written);

// Tasks of the sequence's plan (with `shard`'s keyframes) whose stored signature is not current after a merge.
StatusOr<int> TrackTasksMissing(const ProjectStore& store, const TrackJobOptions& settings,
                                const SequenceRecord& sequence, const TrackShard& shard);

}  // namespace twinlabel
