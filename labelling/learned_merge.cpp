#include "labelling/learned_merge.h"

#include <map>
#include <vector>

namespace twinlabel {

Status CheckLearnedShard(const ProjectStore& store, const std::string& path, const LearnedShard& s,
                         const std::string& model_digest, SequenceRecord* sequence) {
  const std::string file = "shard file " + path;
  if (std::string foreign = ForeignShardMessage(store, path, s.identity, s.project_path); !foreign.empty())
    return Status::Error(foreign);
  StatusOr<SequenceRecord> found = store.GetSequence(s.identity.sequence_id);
  if (!found.ok()) return found.status();
  *sequence = *found;
  if (!model_digest.empty() && s.model.digest != model_digest) {
    return Status::Error(file + " was made with another model (" + s.model.path + ", version " + s.model.version +
                         ", digest " + s.model.digest + ") than the one given (digest " + model_digest +
                         "); run register learned again with that model; nothing was merged");
  }
  StatusOr<std::string> inputs = LearnedInputsDigest(store, *sequence);
  if (!inputs.ok()) return inputs.status();
  if (s.inputs_digest != *inputs) {
    return Status::Error(file + " is stale: sequence '" + sequence->name +
                         "' changed since its predictions were made (" +
                         FirstDigestDifference(s.inputs_digest, *inputs) +
                         "); run register learned again; nothing was merged");
  }
  for (const LearnedShardPose& p : s.poses) {
    if (p.pose.frame < 0 || p.pose.frame >= sequence->frame_count)
      return Status::Error(file + ": frame " + std::to_string(p.pose.frame) + " is beyond sequence '" +
                           sequence->name + "' (" + std::to_string(sequence->frame_count) +
                           " frames); nothing was merged");
  }
  return Status::Ok();
}

StatusOr<int64_t> WriteLearnedShardPoses(ProjectStore& store, int64_t sequence_id, const LearnedShard& shard) {
  std::map<int64_t, FramePose> wanted;  // a frame asked twice is stored once (its predictions are the same)
  for (const LearnedShardPose& p : shard.poses) wanted[p.pose.frame] = p.pose;
  std::vector<FramePose> changed;
  for (const auto& [frame, pose] : wanted) {
    StatusOr<std::optional<FramePose>> stored = store.ReadFramePose(sequence_id, frame);
    if (!stored.ok()) return stored.status();
    if (!stored->has_value() || !SameStoredPose(**stored, pose)) changed.push_back(pose);
  }
  if (changed.empty()) return int64_t{0};
  if (Status s = store.WriteFramePoses(sequence_id, changed, "register_learned"); !s.ok()) return s;
  return static_cast<int64_t>(changed.size());
}

}  // namespace twinlabel
