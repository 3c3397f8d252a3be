#include <memory>

#include "app/command.h"
#include "labelling/pose_exchange.h"
#include "app/learned_model_identity.h"
#include "labelling/shard_merge.h"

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
  std::string model;  // learned shards must come from this model (and card) when given
  std::string card;
  bool json = false;
};

int RunMerge(const MergeOptions& o) {
  ShardMergeOptions options;
  if (!o.model.empty()) {
    StatusOr<LearnedModelIdentity> model = IdentifyLearnedModel(o.model, o.card);
    if (!model.ok()) return Fail(model.status());
    options.learned_model_digest = model->digest;
  }
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  StatusOr<ShardMergeResult> result = MergeShardFiles(**store, o.files, options);
  if (!result.ok()) return Fail(result.status());
  nlohmann::json files = nlohmann::json::array();
  for (const ShardMergeFileReport& f : result->files) {
    nlohmann::json j = {{"file", f.path},
                        {"kind", f.kind},
                        {"sequence", f.sequence},
                        {"shard", std::to_string(f.shard_index + 1) + "/" + std::to_string(f.shard_count)},
                        {"frames", f.frames},
                        {"frames_written", f.frames_written}};
    if (f.kind == "track") {
      j["tasks"] = f.tasks;
      j["tasks_written"] = f.tasks_written;
      j["tasks_up_to_date"] = f.tasks_up_to_date;
    } else {
      j["model_digest"] = f.model_digest;
    }
    files.push_back(std::move(j));
  }
  const double seconds = result->read_seconds + result->write_seconds;
  nlohmann::json doc = {{"project", o.project},
                        {"files", o.files.size()},
                        {"tasks_written", result->tasks_written},
                        {"tasks_up_to_date", result->tasks_up_to_date},
                        {"tasks_missing", result->tasks_missing},
                        {"learned_shards_missing", result->learned_shards_missing},
                        {"frames_read", result->frames_read},
                        {"frames_written", result->frames_written},
                        {"read_seconds", result->read_seconds},
                        {"write_seconds", result->write_seconds},
                        {"us_per_frame", result->frames_read > 0 ? 1e6 * seconds / result->frames_read : 0.0}};
  if (result->tasks_missing > 0)
    std::cerr << "twinlabel: " << result->tasks_missing
              << " task(s) of the plan are still not tracked (shards not given, or failed)" << std::endl;
  if (result->learned_shards_missing > 0)
    std::cerr << "twinlabel: " << result->learned_shards_missing
              << " shard(s) of a register learned run were not given" << std::endl;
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
      "merge",
      "Import the shard files of `track --out-poses` and `register learned --out-poses` into the project, in one "
      "transaction");
  merge->add_option("PROJECT", m->project, "project file (*.twinlabel)")->required();
  merge->add_option("FILES", m->files,
                    "shard files (pose-track JSON written by track or register learned --out-poses), written in "
                    "this order")
      ->required();
  merge->add_option("--model", m->model,
                    "learned shards must have been made with this ONNX model (and its card) or are refused");
  merge->add_option("--card", m->card, "with --model: its card (default <model>.card.json)");
  merge->add_flag("--json", m->json, "print one JSON document on stdout");
  run = [o, m, merge] { return merge->parsed() ? RunMerge(*m) : RunExport(*o); };
}

}  // namespace twinlabel::app
