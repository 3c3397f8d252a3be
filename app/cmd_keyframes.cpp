#include <iostream>
#include <memory>

#include "app/command.h"
#include "labelling/pose_exchange.h"

namespace twinlabel::app {
namespace {

struct ImportOptions {
  std::string project;
  std::string poses;
  std::string frames;
  std::string sequence;
  std::string source = "imported";
  std::string author;
  bool json = false;
};

int RunImport(const ImportOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if (!o.author.empty()) (*store)->set_author(o.author);
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(o.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  StatusOr<PoseTrack> track = ReadPoseTrack(o.poses);
  if (!track.ok()) return Fail(track.status());
  KeyframeImportOptions options;
  if (!o.frames.empty()) {
    StatusOr<std::vector<int64_t>> frames = ParseFrameList(o.frames);
    if (!frames.ok()) return Fail(frames.status());
    options.frames = *frames;
  }
  options.source = PoseSourceFromName(o.source).value_or(PoseSource::kImported);
  StatusOr<KeyframeImportResult> result = ImportKeyframesFromTrack(**store, *sequence, *track, options, o.poses);
  if (!result.ok()) return Fail(result.status());
  for (const std::string& w : result->warnings) std::cerr << "twinlabel: warning: " << w << std::endl;
  const nlohmann::json doc = {{"project", o.project},         {"sequence", sequence->name},
                              {"imported", result->imported}, {"replaced", result->replaced},
                              {"warnings", result->warnings}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupKeyframes(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto o = std::make_shared<ImportOptions>();
  CLI::App* import = command.add_subcommand("import", "Make keyframes from a pose-track JSON");
  import->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  import->add_option("--poses", o->poses, "pose-track JSON")->required();
  import->add_option("--frames", o->frames, "frames to import, e.g. 0,300,600 or 0-900:300 (default: all)");
  import->add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  import->add_option("--source", o->source, "provenance recorded on the keyframes")
      ->check(CLI::IsMember({"imported", "manual", "registered_icp", "registered_learned"}));
  import->add_option("--author", o->author, "who is importing (default: the project's author)");
  import->add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunImport(*o); };
}

}  // namespace twinlabel::app
