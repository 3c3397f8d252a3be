// `twinlabel calib set`: replace a sequence's calibration (e.g. an estimated pinhole guess), audited and undoable.
#include <cmath>
#include <memory>

#include "app/command.h"
#include "labelling/calibration_command.h"
#include "labelling/undo_stack.h"

namespace twinlabel::app {
namespace {

struct CalibSetOptions {
  std::string project;
  std::string sequence;
  std::string calibration;
  std::string author;
  bool json = false;
};

nlohmann::json CameraJson(const CameraModel& c) {
  return {{"K", {{c.fx, 0.0, c.cx}, {0.0, c.fy, c.cy}, {0.0, 0.0, 1.0}}},
          {"dist", c.Distortion()},
          {"width", c.width},
          {"height", c.height}};
}

int RunCalibSet(const CalibSetOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if ((*store)->read_only())
    return Fail("cannot change the calibration: " + o.project + " is read-only (" + (*store)->read_only_reason() +
                ")");
  if (!o.author.empty()) (*store)->set_author(o.author);
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(o.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  StatusOr<CalibrationChange> change = PrepareCalibrationChange(**store, *sequence, o.calibration);
  if (!change.ok()) return Fail(change.status());
  UndoStack undo(**store);
  if (Status s = undo.Apply(std::make_unique<CalibrationCommand>(sequence->id, o.calibration, change->after));
      !s.ok())
    return Fail(s.WithContext("cannot store the calibration"));
  nlohmann::json keyframes = nlohmann::json::array();
  double mean_all = 0.0, max_all = 0.0;
  for (const OverlayMotion& m : change->keyframes) {
    keyframes.push_back({{"frame", m.frame}, {"mean_px", m.mean_px}, {"max_px", m.max_px}, {"points", m.points}});
    mean_all += m.mean_px;
    max_all = std::max(max_all, m.max_px);
  }
  if (!change->keyframes.empty()) mean_all /= static_cast<double>(change->keyframes.size());
  nlohmann::json doc = {{"project", o.project},
                        {"sequence", sequence->name},
                        {"calibration", o.calibration},
                        {"before", CameraJson(change->before)},
                        {"after", CameraJson(change->after)},
                        {"estimated_before", !change->mark_before.empty()},
                        {"intrinsics_source_before", change->mark_before.empty() ? "calibration" : change->mark_before},
                        {"intrinsics_estimated", false},
                        {"keyframe_overlay_motion", keyframes},
                        {"overlay_motion_mean_px", mean_all},
                        {"overlay_motion_max_px", max_all},
                        {"warnings", change->warnings}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupCalib(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto o = std::make_shared<CalibSetOptions>();
  CLI::App* set = command.add_subcommand(
      "set", "Replace a sequence's calibration (e.g. the --fov estimate); prints how far the keyframes' overlays move");
  set->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  set->add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  set->add_option("--calib", o->calibration, "camera calibration (OpenCV YAML/XML, ...); a pure resize of the "
                                             "video's size is scaled, another size refused")
      ->required();
  set->add_option("--author", o->author, "who is editing (default: the project's author)");
  set->add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunCalibSet(*o); };
}

}  // namespace twinlabel::app
