#pragma once
// `twinlabel poses merge`: writes shard files into the project, all in one transaction, so that shards computed on
// other machines never share the SQLite file. Two kinds of file are merged: those of `track --shard K/N --out-poses
// FILE` (labelling/track_shard.h, labelling/track_merge.h) and those of `register learned --shard K/N --out-poses
// FILE` (labelling/learned_shard.h, labelling/learned_merge.h). Every file is read and checked before anything is
// written; a file that is truncated, from another project, from other settings or another model, or stale is
// refused with a message naming it, and nothing at all is written. The files are written in the order given. The
// merged project holds the same rows as a single-process run; merging the same files twice changes nothing.
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "labelling/project_store.h"
#include "labelling/track_job.h"

namespace twinlabel {

struct ShardMergeOptions {
  // The tracking settings track shards must have been made with (those a `twinlabel track` run would use now).
  TrackJobOptions track_settings;
  // When not empty: the digest (LearnedModelIdentity::digest) that every learned shard's model must have. Whether
  // or not it is given, the learned shards of one sequence in one merge must all come from one model.
  std::string learned_model_digest;
};

struct ShardMergeFileReport {
  std::string path;
  std::string kind;  // "track" or "learned"
  std::string sequence;
  int shard_index = 0;  // 0-based
  int shard_count = 1;
  int tasks = 0;  // track shards
  int tasks_written = 0;
  int tasks_up_to_date = 0;  // already stored with the same signature (or given twice)
  int64_t frames = 0;        // poses in the file
  int64_t frames_written = 0;
  std::string model_digest;  // learned shards
};

struct ShardMergeResult {
  std::vector<ShardMergeFileReport> files;
  int tasks_written = 0;
  int tasks_up_to_date = 0;
  int64_t frames_read = 0;
  int64_t frames_written = 0;
  // Tasks of the merged sequences' plans that are still not up to date after the merge (their shards were not given).
  int tasks_missing = 0;
  // Learned runs (a sequence and a model) whose shards were not all given: K/N numbers absent from the files.
  int learned_shards_missing = 0;
  double read_seconds = 0.0;   // reading and checking the files
  double write_seconds = 0.0;  // the transaction
};

// Merges the shard files `paths` into `store`.
StatusOr<ShardMergeResult> MergeShardFiles(ProjectStore& store, const std::vector<std::string>& paths,
                                           const ShardMergeOptions& options = ShardMergeOptions());

}  // namespace twinlabel
