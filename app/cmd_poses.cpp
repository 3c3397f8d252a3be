#include <memory>

#include "app/command.h"
#include "labelling/pose_exchange.h"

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
  run = [o] { return RunExport(*o); };
}

}  // namespace twinlabel::app
