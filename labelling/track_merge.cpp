#include "labelling/track_merge.h"

#include <chrono>
#include <map>
#include <set>
#include <sstream>

#include "labelling/track_shard.h"

namespace twinlabel {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The first "name=value" item where two settings digests differ, for the message.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string ia, ib;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(sa, ia, ';'));
    const bool more_b = static_cast<bool>(std::getline(sb, ib, ';'));
    if (!more_a && !more_b) return "";
    if (!more_a) ia = "(absent)";
    if (!more_b) ib = "(absent)";
    if (ia != ib) return "file " + ia + ", now " + ib;
  }
}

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

struct CheckedShard {
  std::string path;
  TrackShard shard;
  SequenceRecord sequence;
};

Status CheckShard(const ProjectStore& store, const TrackJobOptions& settings, CheckedShard& c) {
  const TrackShard& s = c.shard;
  const std::string file = "shard file " + c.path;
  StatusOr<SequenceRecord> sequence = store.GetSequence(s.identity.sequence_id);
  StatusOr<TrackShardIdentity> here =
      sequence.ok() ? ShardIdentityOf(store, *sequence) : StatusOr<TrackShardIdentity>(sequence.status());
  if (!here.ok() || *here != s.identity) {
    return Status::Error(file + " was made from another project (" +
                         (s.project_path.empty() ? std::string("") : s.project_path + ", ") + "sequence '" +
                         s.identity.sequence_name + "' created " + s.identity.sequence_created_at + ") than " +
                         store.path() + "; nothing was merged");
  }
  c.sequence = *sequence;
  if (s.frame_count != c.sequence.frame_count) {
    return Status::Error(file + " was tracked on a video of " + std::to_string(s.frame_count) +
                         " frames but sequence '" + c.sequence.name + "' has " +
                         std::to_string(c.sequence.frame_count) + "; nothing was merged");
  }
  const std::string digest = TrackJobSettingsDigest(settings, c.sequence);
  if (s.settings_digest != digest) {
    return Status::Error(file + " was made with other tracking settings than this build uses (" +
                         FirstDifference(s.settings_digest, digest) + "); track the shard again; nothing was merged");
  }
  StatusOr<std::vector<KeyframeRecord>> keys = store.ListKeyframes(c.sequence.id);
  if (!keys.ok()) return keys.status();
  if (const std::string why = KeyframeDifference(s.keyframes, *keys); !why.empty()) {
    return Status::Error(file + " was made from other keyframes than the project holds now (" + why +
                         "); track the shard again; nothing was merged");
  }
  StatusOr<std::vector<TrackTask>> plan = PlanTrackTasks(s.keyframes, c.sequence.frame_count);
  if (!plan.ok()) return plan.status().WithContext(file);
  for (const TrackTaskOutput& o : s.tasks) {
    bool planned = false;
    for (const TrackTask& t : *plan) {
      if (t.kind == o.task.kind && t.first == o.task.first && t.last == o.task.last && t.key0 == o.task.key0 &&
          t.key1 == o.task.key1) {
        planned = TaskSignature(t, s.keyframes, c.sequence.frame_count, digest) == o.signature;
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

}  // namespace

StatusOr<TrackMergeResult> MergeTrackShards(ProjectStore& store, const std::vector<std::string>& paths,
                                            const TrackJobOptions& settings) {
  if (paths.empty()) return Status::Error("no shard files to merge");
  if (store.read_only()) return Status::Error("cannot merge: project " + store.path() + " is read-only (" +
                                              store.read_only_reason() + ")");
  TrackMergeResult result;
  const auto t_read = Clock::now();
  std::vector<CheckedShard> shards;
  for (const std::string& path : paths) {
    StatusOr<TrackShard> shard = ReadTrackShard(path);
    if (!shard.ok()) return Status::Error(shard.status().message() + "; nothing was merged");
    shards.push_back({path, std::move(*shard), {}});
    if (Status s = CheckShard(store, settings, shards.back()); !s.ok()) return s;
  }
  result.read_seconds = SecondsSince(t_read);

  const auto t_write = Clock::now();
  std::set<std::pair<int64_t, int64_t>> written;  // (sequence, first frame) merged by this call
  Status merged = store.RunInTransaction([&]() -> Status {
    for (CheckedShard& c : shards) {
      TrackMergeFileReport report;
      report.path = c.path;
      report.sequence = c.sequence.name;
      report.shard_index = c.shard.shard_index;
      report.shard_count = c.shard.shard_count;
      for (const TrackTaskOutput& o : c.shard.tasks) {
        ++report.tasks;
        report.frames += static_cast<int64_t>(o.poses.size());
        StatusOr<std::optional<std::string>> stored = store.GetSetting(TrackSignatureKey(c.sequence.id, o.task));
        if (!stored.ok()) return stored.status();
        const bool same = o.whole && stored->has_value() && **stored == o.signature;
        if (same || !written.insert({c.sequence.id, o.clear_first}).second) {
          ++report.tasks_up_to_date;
          continue;
        }
        if (Status s = WriteTrackTaskOutput(store, c.sequence.id, o); !s.ok()) return s.WithContext(c.path);
        ++report.tasks_written;
        result.frames_written += static_cast<int64_t>(o.poses.size());
      }
      result.tasks_written += report.tasks_written;
      result.tasks_up_to_date += report.tasks_up_to_date;
      result.frames_read += report.frames;
      result.files.push_back(std::move(report));
    }
    return Status::Ok();
  });
  if (!merged.ok()) return merged;
  result.write_seconds = SecondsSince(t_write);

  // What the merged sequences still lack: tasks of their plans whose stored signature is not current.
  std::set<int64_t> seen;
  for (const CheckedShard& c : shards) {
    if (!seen.insert(c.sequence.id).second) continue;
    const std::string digest = TrackJobSettingsDigest(settings, c.sequence);
    StatusOr<std::vector<TrackTask>> plan = PlanTrackTasks(c.shard.keyframes, c.sequence.frame_count);
    if (!plan.ok()) return plan.status();
    for (const TrackTask& t : *plan) {
      StatusOr<std::optional<std::string>> stored = store.GetSetting(TrackSignatureKey(c.sequence.id, t));
      if (!stored.ok()) return stored.status();
      if (!stored->has_value() || **stored != TaskSignature(t, c.shard.keyframes, c.sequence.frame_count, digest))
        ++result.tasks_missing;
    }
  }
  return result;
}

}  // namespace twinlabel
