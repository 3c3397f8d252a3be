// `twinlabel relink`: point a sequence at its moved video, calibration or twin; stored in the project (audited, an
// undoable edit), so every command that opens the sequence uses the new file.
#include <memory>

#include "app/command.h"
#include "labelling/relink.h"
#include "labelling/undo_stack.h"

namespace twinlabel::app {
namespace {

struct RelinkArgs {
  std::string project, sequence, video, calibration, twin, author;
  bool force = false, json = false;
};

int RunRelink(const RelinkArgs& a) {
  const int given = !a.video.empty() + !a.calibration.empty() + !a.twin.empty();
  if (given != 1) {
    std::cerr << "twinlabel: relink needs exactly one of --video, --calib and --twin\n";
    return kExitUsage;
  }
  const RelinkTarget target = !a.video.empty()         ? RelinkTarget::kVideo
                              : !a.calibration.empty() ? RelinkTarget::kCalibration
                                                       : RelinkTarget::kTwin;
  const std::string& path = !a.video.empty() ? a.video : !a.calibration.empty() ? a.calibration : a.twin;
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(a.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if ((*store)->read_only())
    return Fail("cannot relink: " + a.project + " is read-only (" + (*store)->read_only_reason() + ")");
  if (!a.author.empty()) (*store)->set_author(a.author);
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(a.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  UndoStack history(**store);
  StatusOr<RelinkPlan> plan = RelinkSequence(**store, history, sequence->id, target, path, a.force);
  if (!plan.ok()) return Fail(plan.status());
  for (const std::string& w : plan->warnings) std::cerr << "twinlabel: warning: " << w << "\n";
  const nlohmann::json doc = {{"project", a.project},
                              {"sequence", plan->sequence.name},
                              {"relinked", RelinkTargetName(target)},
                              {"before", plan->before},
                              {"after", plan->after},
                              {"forced", a.force},
                              {"warnings", plan->warnings}};
  if (a.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupRelink(CLI::App& command, Runner& run) {
  auto a = std::make_shared<RelinkArgs>();
  command.add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  command.add_option("--sequence", a->sequence, "sequence name or id (default: the only one)");
  command.add_option("--video", a->video, "the sequence's moved video (same size and frame count)");
  command.add_option("--calib", a->calibration, "the sequence's moved calibration (same intrinsics)");
  command.add_option("--twin", a->twin, "the twin's moved description (twin.json, mesh folder or file; same structures)");
  command.add_flag("--force", a->force, "relink although the frame count, intrinsics or structure names differ");
  command.add_option("--author", a->author, "who is editing (default: the project's author)");
  command.add_flag("--json", a->json, "print one JSON document on stdout");
  run = [a] { return RunRelink(*a); };
}

}  // namespace twinlabel::app
