#include "labelling/shard_merge.h"

#include <chrono>
#include <map>
#include <optional>
#include <set>

#include "labelling/learned_merge.h"
#include "labelling/learned_shard.h"
#include "labelling/track_merge.h"
#include "labelling/track_shard.h"

namespace twinlabel {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One file, read and checked: exactly one of the two shards is set.
struct CheckedFile {
  std::string path;
  std::optional<TrackShard> track;
  std::optional<LearnedShard> learned;
  SequenceRecord sequence;
};

StatusOr<CheckedFile> ReadAndCheck(const ProjectStore& store, const std::string& path,
                                   const ShardMergeOptions& options) {
  CheckedFile c;
  c.path = path;
  StatusOr<PoseTrack> track = ReadShardPoseTrack(path);
  if (!track.ok()) return track.status();
  if (IsLearnedShard(*track)) {
    StatusOr<LearnedShard> shard = ParseLearnedShard(path, *track);
    if (!shard.ok()) return shard.status();
    c.learned = std::move(*shard);
    if (Status s = CheckLearnedShard(store, path, *c.learned, options.learned_model_digest, &c.sequence); !s.ok())
      return s;
    return c;
  }
  StatusOr<TrackShard> shard = ParseTrackShard(path, *track);
  if (!shard.ok()) return shard.status();
  c.track = std::move(*shard);
  if (Status s = CheckTrackShard(store, options.track_settings, path, *c.track, &c.sequence); !s.ok()) return s;
  return c;
}

}  // namespace

StatusOr<ShardMergeResult> MergeShardFiles(ProjectStore& store, const std::vector<std::string>& paths,
                                           const ShardMergeOptions& options) {
  if (paths.empty()) return Status::Error("no shard files to merge");
  if (store.read_only()) return Status::Error("cannot merge: project " + store.path() + " is read-only (" +
                                              store.read_only_reason() + ")");
  ShardMergeResult result;
  const auto t_read = Clock::now();
  std::vector<CheckedFile> files;
  std::map<int64_t, const CheckedFile*> learned_model_of;  // sequence -> its first learned shard
  for (const std::string& path : paths) {
    StatusOr<CheckedFile> c = ReadAndCheck(store, path, options);
    if (!c.ok()) {
      const std::string& m = c.status().message();
      const std::string tail = "; nothing was merged";
      if (m.size() >= tail.size() && m.compare(m.size() - tail.size(), tail.size(), tail) == 0) return c.status();
      return Status::Error(m + tail);
    }
    files.push_back(std::move(*c));
  }
  for (const CheckedFile& c : files) {
    if (!c.learned) continue;
    auto [it, first] = learned_model_of.emplace(c.sequence.id, &c);
    if (!first && it->second->learned->model.digest != c.learned->model.digest) {
      return Status::Error("shard file " + c.path + " was made with another model (digest " +
                           c.learned->model.digest + ") than shard file " + it->second->path + " (digest " +
                           it->second->learned->model.digest + ") for sequence '" + c.sequence.name +
                           "'; merge the shards of one model; nothing was merged");
    }
  }
  result.read_seconds = SecondsSince(t_read);

  const auto t_write = Clock::now();
  std::set<std::pair<int64_t, int64_t>> written;  // (sequence, first frame) of the track tasks merged by this call
  Status merged = store.RunInTransaction([&]() -> Status {
    for (const CheckedFile& c : files) {
      ShardMergeFileReport report;
      report.path = c.path;
      report.sequence = c.sequence.name;
      if (c.track) {
        report.kind = "track";
        report.shard_index = c.track->shard_index;
        report.shard_count = c.track->shard_count;
        report.tasks = static_cast<int>(c.track->tasks.size());
        for (const TrackTaskOutput& o : c.track->tasks) report.frames += static_cast<int64_t>(o.poses.size());
        StatusOr<TrackShardWrite> w = WriteTrackShardTasks(store, c.sequence.id, *c.track, &written);
        if (!w.ok()) return w.status().WithContext(c.path);
        report.tasks_written = w->tasks_written;
        report.tasks_up_to_date = w->tasks_up_to_date;
        report.frames_written = w->frames_written;
      } else {
        report.kind = "learned";
        report.shard_index = c.learned->shard_index;
        report.shard_count = c.learned->shard_count;
        report.frames = static_cast<int64_t>(c.learned->poses.size());
        report.model_digest = c.learned->model.digest;
        StatusOr<int64_t> w = WriteLearnedShardPoses(store, c.sequence.id, *c.learned);
        if (!w.ok()) return w.status().WithContext(c.path);
        report.frames_written = *w;
      }
      result.tasks_written += report.tasks_written;
      result.tasks_up_to_date += report.tasks_up_to_date;
      result.frames_read += report.frames;
      result.frames_written += report.frames_written;
      result.files.push_back(std::move(report));
    }
    return Status::Ok();
  });
  if (!merged.ok()) return merged;
  result.write_seconds = SecondsSince(t_write);

  // What the merged sequences still lack: tasks of their plans whose stored signature is not current, and shard
  // numbers of a learned run that no file had.
  std::set<int64_t> seen;
  std::map<std::pair<int64_t, int>, std::set<int>> learned_parts;  // (sequence, N) -> K given
  for (const CheckedFile& c : files) {
    if (c.learned) {
      learned_parts[{c.sequence.id, c.learned->shard_count}].insert(c.learned->shard_index);
      continue;
    }
    if (!seen.insert(c.sequence.id).second) continue;
    StatusOr<int> missing = TrackTasksMissing(store, options.track_settings, c.sequence, *c.track);
    if (!missing.ok()) return missing.status();
    result.tasks_missing += *missing;
  }
  for (const auto& [run, given] : learned_parts)
    result.learned_shards_missing += run.second - static_cast<int>(given.size());
  return result;
}

}  // namespace twinlabel
