#pragma once
// `twinlabel poses merge`: writes the shard files of `track --shard K/N --out-poses FILE` (labelling/track_shard.h)
// into the project, all in one transaction, so that shards tracked on other machines never share the SQLite file.
// The merged project holds the same rows as a single-process run. A file that is truncated, from another project,
// or made from other keyframes, video length or tracking settings than the project and this build hold now is
// refused with a message naming it, and nothing is written. Tasks already stored with the same signature are left
// as they are, so merging the same files twice changes nothing.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/track_job.h"

namespace twinlabel {

struct TrackMergeFileReport {
  std::string path;
  std::string sequence;
  int shard_index = 0;  // 0-based
  int shard_count = 1;
  int tasks = 0;
  int tasks_written = 0;
  int tasks_up_to_date = 0;  // already stored with the same signature (or given twice)
  int64_t frames = 0;        // poses in the file
};

struct TrackMergeResult {
  std::vector<TrackMergeFileReport> files;
  int tasks_written = 0;
  int tasks_up_to_date = 0;
  int64_t frames_read = 0;
  int64_t frames_written = 0;
  // Tasks of the merged sequences' plans that are still not up to date after the merge (their shards were not given).
  int tasks_missing = 0;
  double read_seconds = 0.0;   // reading and checking the files
  double write_seconds = 0.0;  // the transaction
};

// Merges `paths` into `store`. `settings` gives the tracking settings the files must have been made with (those a
// `twinlabel track` run would use now: the default options unless the caller changed them).
StatusOr<TrackMergeResult> MergeTrackShards(ProjectStore& store, const std::vector<std::string>& paths,
                                            const TrackJobOptions& settings = TrackJobOptions());

}  // namespace twinlabel
