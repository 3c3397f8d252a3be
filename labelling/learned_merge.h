#pragma once
// The learned half of `twinlabel poses merge` (labelling/shard_merge.h): checks a shard file of `register learned
// --shard K/N --out-poses FILE` (labelling/learned_shard.h) against the project, and writes its predictions as a
// single `register learned --write` run stores them. A file from another project, made with another model than the
// one asked for, or from other sequence inputs (calibration, video length, prototype registration) than the project
// holds now is refused with a message naming it. Frames already stored with the very same pose are left alone, so
// merging the same files twice changes nothing.
#include <cstdint>
#include <string>

#include "core/status.h"
#include "labelling/learned_shard.h"
#include "labelling/project_store.h"

namespace twinlabel {

// Checks `shard` (read from `path`) against `store`; `model_digest`, when not empty, is the digest the model must
// have (LearnedModelIdentity::digest of the model the caller names). Sets `sequence` to its sequence.
Status CheckLearnedShard(const ProjectStore& store, const std::string& path, const LearnedShard& shard,
                         const std::string& model_digest, SequenceRecord* sequence);

// Writes the checked shard's poses that the project does not already hold bit for bit (within the caller's
// transaction, with the action name `register learned --write` uses); returns the frames written.
StatusOr<int64_t> WriteLearnedShardPoses(ProjectStore& store, int64_t sequence_id, const LearnedShard& shard);

}  // namespace twinlabel
