#include "labelling/track_merge.h"

#include <map>

namespace twinlabel {
namespace {

bool SamePose(const Rigid3& a, const Rigid3& b) {
  return a.rotation.coeffs() == b.rotation.coeffs() && a.translation == b.translation;
}

// Why the shard's keyframes are not the project's, or "" when they are the same (frames and exact poses).
std::string KeyframeDifference(const std::vector<PlanKeyframe>& shard, const std::vector<KeyframeRecord>& now) {
  std::map<int64_t, const Rigid3*> a, b;
  for (const PlanKeyframe& k : shard) a[k.frame] = &k.cam_from_twin;
  for (const KeyframeRecord& k : now) b[k.frame] = &k.cam_from_twin;
  for (const auto& [frame, pose] : b) {
    auto it = a.find(frame);
    if (it == a.end()) return "keyframe " + std::to_string(frame) + " was added since";
    if (!SamePose(*it->second, *pose)) return "keyframe " + std::to_string(frame) + " was edited since";
  }
  for (const auto& [frame, pose] : a)
    if (!b.count(frame)) return "keyframe " + std::to_string(frame) + " was removed since";
  return "";
}

bool IsTrackedSource(PoseSource s) {
  return s == PoseSource::kTrackedForward || s == PoseSource::kTrackedBackward || s == PoseSource::kFused ||
         s == PoseSource::kInterpolated;
}

// The project already holds what a part of a task would write: the same computed poses (bit for bit), gaps and
// arrivals on [clear_first, clear_last].
StatusOr<bool> StoredPartMatches(const ProjectStore& store, int64_t sequence_id, const TrackTaskOutput& o) {
  StatusOr<std::vector<FramePose>> poses = store.ReadFramePoses(sequence_id, o.clear_first, o.clear_last);
  if (!poses.ok()) return poses.status();
  std::vector<FramePose> tracked;
  for (const FramePose& p : *poses)
    if (IsTrackedSource(p.source)) tracked.push_back(p);
  if (tracked.size() != o.poses.size()) return false;
  for (size_t i = 0; i < tracked.size(); ++i)
    if (!SameStoredPose(tracked[i], o.poses[i])) return false;
  StatusOr<std::vector<TrackGap>> gaps = store.ReadTrackGaps(sequence_id, o.clear_first, o.clear_last);
  if (!gaps.ok()) return gaps.status();
  if (gaps->size() != o.gaps.size()) return false;
  for (size_t i = 0; i < gaps->size(); ++i) {
    const TrackGap& g = (*gaps)[i];
    const TrackGap& h = o.gaps[i];
    // Unclipped: a stored gap reaching beyond the part would be cut by a write.
    if (g.first != h.first || g.last != h.last || g.reason != h.reason) return false;
  }
  if (o.arrivals.empty()) return true;
  StatusOr<std::vector<TrackArrival>> arrivals = store.ReadTrackArrivals(sequence_id);
  if (!arrivals.ok()) return arrivals.status();
  for (const TrackArrival& a : o.arrivals) {
    bool found = false;
    for (const TrackArrival& b : *arrivals)
      found = found || (a.keyframe == b.keyframe && a.from_keyframe == b.from_keyframe &&
                        SamePose(a.cam_from_twin, b.cam_from_twin) && a.residual_mm == b.residual_mm);
    if (!found) return false;
  }
  return true;
}

}  // namespace

Status CheckTrackShard(const ProjectStore& store, const TrackJobOptions& settings, const std::string& path,
                       const TrackShard& s, SequenceRecord* sequence) {
  const std::string file = "shard file " + path;
  if (std::string foreign = ForeignShardMessage(store, path, s.identity, s.project_path); !foreign.empty())
    return Status::Error(foreign);
  StatusOr<SequenceRecord> found = store.GetSequence(s.identity.sequence_id);
  if (!found.ok()) return found.status();
  *sequence = *found;
  if (s.frame_count != sequence->frame_count) {
    return Status::Error(file + " was tracked on a video of " + std::to_string(s.frame_count) +
                         " frames but sequence '" + sequence->name + "' has " +
                         std::to_string(sequence->frame_count) + "; nothing was merged");
  }
  const std::string digest = TrackJobSettingsDigest(settings, *sequence);
  if (s.settings_digest != digest) {
    return Status::Error(file + " was made with other tracking settings than this build uses (" +
                         FirstDigestDifference(s.settings_digest, digest) +
                         "); track the shard again; nothing was merged");
  }
  StatusOr<std::vector<KeyframeRecord>> keys = store.ListKeyframes(sequence->id);
  if (!keys.ok()) return keys.status();
  if (const std::string why = KeyframeDifference(s.keyframes, *keys); !why.empty()) {
    return Status::Error(file + " was made from other keyframes than the project holds now (" + why +
                         "); track the shard again; nothing was merged");
  }
  StatusOr<std::vector<TrackTask>> plan = PlanTrackTasks(s.keyframes, sequence->frame_count);
  if (!plan.ok()) return plan.status().WithContext(file);
  for (const TrackTaskOutput& o : s.tasks) {
    bool planned = false;
    for (const TrackTask& t : *plan) {
      if (t.kind == o.task.kind && t.first == o.task.first && t.last == o.task.last && t.key0 == o.task.key0 &&
          t.key1 == o.task.key1) {
        planned = TaskSignature(t, s.keyframes, sequence->frame_count, digest) == o.signature;
      }
    }
    if (!planned) {
      return Status::Error(file + ": task " + std::to_string(o.task.first) + "-" + std::to_string(o.task.last) +
                           " is not a task of the project's plan with these keyframes and settings; nothing was "
                           "merged");
    }
  }
  return Status::Ok();
}

StatusOr<TrackShardWrite> WriteTrackShardTasks(ProjectStore& store, int64_t sequence_id, const TrackShard& shard,
                                               std::set<std::pair<int64_t, int64_t>>* written) {
  TrackShardWrite w;
  for (const TrackTaskOutput& o : shard.tasks) {
    bool same = false;
    if (o.whole) {
      StatusOr<std::optional<std::string>> stored = store.GetSetting(TrackSignatureKey(sequence_id, o.task));
      if (!stored.ok()) return stored.status();
      same = stored->has_value() && **stored == o.signature;
    } else {
      StatusOr<bool> matches = StoredPartMatches(store, sequence_id, o);
      if (!matches.ok()) return matches.status();
      same = *matches;
    }
    if (same || !written->insert({sequence_id, o.clear_first}).second) {
      ++w.tasks_up_to_date;
      continue;
    }
    if (Status s = WriteTrackTaskOutput(store, sequence_id, o); !s.ok()) return s;
    ++w.tasks_written;
    w.frames_written += static_cast<int64_t>(o.poses.size());
  }
  return w;
}

StatusOr<int> TrackTasksMissing(const ProjectStore& store, const TrackJobOptions& settings,
                                const SequenceRecord& sequence, const TrackShard& shard) {
  const std::string digest = TrackJobSettingsDigest(settings, sequence);
  StatusOr<std::vector<TrackTask>> plan = PlanTrackTasks(shard.keyframes, sequence.frame_count);
  if (!plan.ok()) return plan.status();
  int missing = 0;
  for (const TrackTask& t : *plan) {
    StatusOr<std::optional<std::string>> stored = store.GetSetting(TrackSignatureKey(sequence.id, t));
    if (!stored.ok()) return stored.status();
    if (!stored->has_value() || **stored != TaskSignature(t, shard.keyframes, sequence.frame_count, digest))
      ++missing;
  }
  return missing;
}

}  // namespace twinlabel
