#include <memory>

#include "app/command.h"
#include "labelling/pose_exchange.h"
#include "labelling/track_merge.h"

namespace twinlabel::app {
namespace {

struct ExportOptions {
  std::string project;
  std::string out;
  std::string sequence;
  std::string which = "all";
  bool json = false;
};

int RunExport(const ExportOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(o.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  const PoseSelection selection = PoseSelectionFromName(o.which).value_or(PoseSelection::kAll);
  StatusOr<PoseTrack> track = ExportPoseTrack(**store, *sequence, selection);
  if (!track.ok()) return Fail(track.status());
  if (track->frames.empty())
    return Fail("sequence '" + sequence->name + "' has no poses to export (--which " + o.which + ")");
  if (Status s = WritePoseTrack(o.out, *track); !s.ok()) return Fail(s);
  nlohmann::json by_source = nlohmann::json::object();
  for (const PoseTrackFrame& f : track->frames) {
    const std::string source = f.extra.value("source", "unknown");
    by_source[source] = by_source.value(source, 0) + 1;
  }
  const nlohmann::json doc = {{"out", o.out},
                              {"sequence", sequence->name},
                              {"which", o.which},
                              {"frames", track->frames.size()},
                              {"first", track->frames.front().index},
                              {"last", track->frames.back().index},
                              {"by_source", by_source}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

struct MergeOptions {
  std::string project;
  std::vector<std::string> files;
  bool json = false;
};

int RunMerge(const MergeOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  StatusOr<TrackMergeResult> result = MergeTrackShards(**store, o.files);
  if (!result.ok()) return Fail(result.status());
  nlohmann::json files = nlohmann::json::array();
  for (const TrackMergeFileReport& f : result->files) {
    files.push_back({{"file", f.path},
                     {"sequence", f.sequence},
                     {"shard", std::to_string(f.shard_index + 1) + "/" + std::to_string(f.shard_count)},
                     {"tasks", f.tasks},
                     {"tasks_written", f.tasks_written},
                     {"tasks_up_to_date", f.tasks_up_to_date},
                     {"frames", f.frames}});
  }
  const double seconds = result->read_seconds + result->write_seconds;
  nlohmann::json doc = {{"project", o.project},
                        {"files", o.files.size()},
                        {"tasks_written", result->tasks_written},
                        {"tasks_up_to_date", result->tasks_up_to_date},
                        {"tasks_missing", result->tasks_missing},
                        {"frames_read", result->frames_read},
                        {"frames_written", result->frames_written},
                        {"read_seconds", result->read_seconds},
                        {"write_seconds", result->write_seconds},
                        {"us_per_frame", result->frames_read > 0 ? 1e6 * seconds / result->frames_read : 0.0}};
  if (result->tasks_missing > 0)
    std::cerr << "twinlabel: " << result->tasks_missing
              << " task(s) of the plan are still not tracked (shards not given, or failed)" << std::endl;
  if (o.json) {
    doc["file_list"] = files;
    PrintJson(doc);
  } else {
    PrintHuman(doc);
  }
  return kExitOk;
}

}  // namespace

void SetupPoses(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto o = std::make_shared<ExportOptions>();
  CLI::App* out = command.add_subcommand("export", "Write poses as pose-track JSON with source and quality");
  out->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  out->add_option("--out", o->out, "pose-track JSON to write")->required();
  out->add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  out->add_option("--which", o->which, "all, keyframes or tracked")
      ->check(CLI::IsMember({"all", "keyframes", "tracked"}));
  out->add_flag("--json", o->json, "print one JSON document on stdout");
  auto m = std::make_shared<MergeOptions>();
  CLI::App* merge = command.add_subcommand(
      "merge", "Import the shard files of `track --out-poses` into the project, in one transaction");
  merge->add_option("PROJECT", m->project, "project file (*.twinlabel)")->required();
  merge->add_option("FILES", m->files, "shard files (pose-track JSON written by track --out-poses)")->required();
  merge->add_flag("--json", m->json, "print one JSON document on stdout");
  run = [o, m, merge] { return merge->parsed() ? RunMerge(*m) : RunExport(*o); };
}

}  // namespace twinlabel::app
