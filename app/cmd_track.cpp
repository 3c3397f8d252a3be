#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "app/command.h"
#include "core/job.h"
#include "labelling/sequence_context.h"
#include "labelling/track_job.h"
#include "labelling/track_shard.h"

namespace twinlabel::app {
namespace {

struct TrackCliOptions {
  std::string project;
  std::string sequence;
  int64_t from = 0;
  int64_t to = -1;
  std::string shard;
  int threads = 1;
  bool force = false;
  bool json = false;
  std::string out_poses;
};

// Writes the run's task outputs as a shard file (labelling/track_shard.h) for `poses merge`.
Status WriteShardFile(const ProjectStore& store, const TrackJobOptions& options, const TrackJobResult& result,
                      const std::string& path) {
  StatusOr<SequenceRecord> sequence = store.GetSequence(result.sequence_id);
  if (!sequence.ok()) return sequence.status();
  StatusOr<TrackShardIdentity> identity = ShardIdentityOf(store, *sequence);
  if (!identity.ok()) return identity.status();
  TrackShard shard;
  shard.identity = *identity;
  shard.project_path = store.path();
  shard.camera = SequenceCamera(*sequence);
  shard.fps = sequence->fps;
  shard.frame_count = result.frame_count;
  shard.settings_digest = result.settings_digest;
  shard.keyframes = result.keyframes;
  shard.shard_index = options.shard_index;
  shard.shard_count = options.shard_count;
  shard.from = options.from;
  shard.to = options.to;
  shard.tasks_in_plan = result.tasks_in_plan;
  shard.tasks = result.outputs;
  return WriteTrackShard(path, shard);
}

// Progress on stderr: a bar redrawn in place on a terminal, otherwise a line every few seconds.
void ShowProgress(const Job& job, const std::atomic<bool>& done) {
  const bool tty = isatty(STDERR_FILENO) != 0;
  const auto interval = std::chrono::milliseconds(tty ? 200 : 5000);
  auto last = std::chrono::steady_clock::now();
  while (!done) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto now = std::chrono::steady_clock::now();
    if (now - last < interval) continue;
    last = now;
    const double p = job.progress();
    if (tty) {
      const int width = 30, filled = static_cast<int>(p * width);
      std::fprintf(stderr, "\rtracking [%s%s] %5.1f%%", std::string(filled, '#').c_str(),
                   std::string(width - filled, ' ').c_str(), 100.0 * p);
    } else {
      std::fprintf(stderr, "tracking: %.1f%% (%lld of %lld frame steps)\n", 100.0 * p,
                   static_cast<long long>(job.done()), static_cast<long long>(job.total()));
    }
    std::fflush(stderr);
  }
  if (tty) std::fprintf(stderr, "\r%60s\r", "");
}

// Shares of the run tasks' frames: tracked (forward, backward or fused), re-acquired, interpolated, lost.
nlohmann::json Coverage(const TrackJobResult& r) {
  const int64_t lost = r.num_lost_no_content + r.num_lost_not_found + r.num_lost_unreached;
  const int64_t tracked = r.num_forward + r.num_backward + r.num_fused - r.num_reacquired;
  const double total = static_cast<double>(tracked + r.num_reacquired + r.num_interpolated + lost);
  auto share = [&](int64_t n) { return total > 0 ? static_cast<double>(n) / total : 0.0; };
  return {{"tracked", share(tracked)},
          {"reacquired", share(r.num_reacquired)},
          {"interpolated", share(r.num_interpolated)},
          {"lost", share(lost)}};
}

int RunTrack(const TrackCliOptions& o) {
  TrackJobOptions options;
  options.sequence = o.sequence;
  options.from = o.from;
  if (o.to >= 0) options.to = o.to;
  if (o.from < 0 || (o.to >= 0 && o.to < o.from)) {
    std::cerr << "twinlabel: --from/--to must give 0 <= A <= B" << std::endl;
    return kExitUsage;
  }
  if (!o.shard.empty()) {
    StatusOr<std::pair<int, int>> shard = ParseShard(o.shard);
    if (!shard.ok()) {
      std::cerr << "twinlabel: " << shard.status().message() << std::endl;
      return kExitUsage;
    }
    options.shard_index = shard->first;
    options.shard_count = shard->second;
  }
  options.threads = o.threads;
  options.force = o.force;
  const bool to_file = !o.out_poses.empty();
  options.collect_outputs = to_file;
  // A shard that writes its own file only reads the project (which may be a read-only copy on a cluster node).
  StatusOr<std::unique_ptr<ProjectStore>> store =
      ProjectStore::Open(o.project, to_file ? OpenMode::kReadOnly : OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if (!to_file && (*store)->read_only()) return Fail("cannot track: " + (*store)->read_only_reason());

  Job job("track");
  std::atomic<bool> done{false};
  std::thread progress([&] { ShowProgress(job, done); });
  StatusOr<TrackJobResult> result = Status::Error("not run");
  try {
    result = RunTrackJob(**store, options, &job);
  } catch (const std::exception& e) {
    result = Status::Error(std::string("tracking failed: ") + e.what());
  }
  done = true;
  progress.join();
  if (!result.ok()) return Fail(result.status());
  if (to_file) {
    if (Status s = WriteShardFile(**store, options, *result, o.out_poses); !s.ok()) return Fail(s);
  }

  nlohmann::json tasks = nlohmann::json::array();
  for (const TrackTaskReport& r : result->tasks) {
    const char* kind = r.task.kind == TrackTaskKind::kInterval ? "interval"
                       : r.task.kind == TrackTaskKind::kBefore ? "before_first"
                                                               : "after_last";
    nlohmann::json t = {{"kind", kind},
                        {"first", r.task.first},
                        {"last", r.task.last},
                        {"state", r.skipped ? "up_to_date" : r.failed ? "failed" : "tracked"},
                        {"frames_written", r.frames_written},
                        {"seconds", r.seconds}};
    if (!r.message.empty()) t["message"] = r.message;
    if (r.frames_lost > 0) t["frames_lost"] = r.frames_lost;
    tasks.push_back(t);
    if (r.failed) std::cerr << "twinlabel: task " << r.task.first << "-" << r.task.last << " failed: " << r.message
                            << std::endl;
  }
  nlohmann::json doc = {{"project", o.project},
                              {"sequence", result->sequence_name},
                              {"tasks", result->tasks_planned},
                              {"tasks_tracked", result->tasks_run},
                              {"tasks_up_to_date", result->tasks_skipped},
                              {"tasks_failed", result->tasks_failed},
                              {"frames_written", result->frames_written},
                              {"fused", result->num_fused},
                              {"tracked_forward", result->num_forward},
                              {"tracked_backward", result->num_backward},
                              {"interpolated", result->num_interpolated},
                              {"reacquired", result->num_reacquired},
                              {"reacquisitions", result->reacquisitions},
                              {"loop_closures", result->loop_closures},
                              {"reacquire_attempts", result->reacquire_attempts},
                              {"reacquire_ms_per_attempt", result->reacquire_ms_per_attempt},
                              {"lost", {{"no_content", result->num_lost_no_content},
                                        {"not_found", result->num_lost_not_found},
                                        {"unreached", result->num_lost_unreached}}},
                              {"coverage", Coverage(*result)},
                              {"mean_confidence", result->mean_confidence},
                              {"seconds", result->seconds},
                              {"frames_per_second", result->frames_per_second},
                              {"task_list", tasks}};
  if (to_file) doc["out_poses"] = o.out_poses;
  if (o.json) PrintJson(doc); else {
    nlohmann::json brief = doc;
    brief.erase("task_list");
    PrintHuman(brief);
  }
  return result->tasks_failed > 0 ? kExitFailed : kExitOk;
}

}  // namespace

void SetupTrack(CLI::App& command, Runner& run) {
  auto o = std::make_shared<TrackCliOptions>();
  command.add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  command.add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  command.add_option("--from", o->from, "first frame that may be written (default 0)");
  command.add_option("--to", o->to, "last frame that may be written (default: the last frame)");
  command.add_option("--shard", o->shard, "K/N: run the K-th (1-based) of N deterministic shards of the work");
  command.add_option("--threads", o->threads, "worker threads, each with its own decoder")
      ->check(CLI::Range(1, 256));
  command.add_flag("--force", o->force, "re-track tasks that are already up to date");
  command.add_option("--out-poses", o->out_poses,
                     "write the results to this shard file (pose-track JSON) instead of the project, which is only "
                     "read; merge the shards with `twinlabel poses merge`");
  command.add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunTrack(*o); };
}

}  // namespace twinlabel::app
