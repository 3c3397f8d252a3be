#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "labelling/project_setup.h"
#include "labelling/record_json.h"
#include "labelling/sequence_stereo.h"

namespace twinlabel::app {
namespace {

struct NewOptions {
  std::string project;
  AddSequenceOptions add;
  AttachStereoOptions stereo;  // right_video_path empty: a mono sequence
  std::string author;
  bool json = false;
};

int RunNew(const NewOptions& o) {
  if (o.add.calibration_path.empty() == (o.add.fov_deg <= 0.0)) {
    Fail(o.add.calibration_path.empty()
             ? "give the camera: --calib C (a calibration file) or --fov DEG (an estimated pinhole camera from the "
               "horizontal field of view, e.g. --fov 70 for a typical 0-degree laparoscope)"
             : "--calib and --fov exclude each other: give a calibration file or a field of view, not both");
    return kExitUsage;
  }
  if (o.add.fov_deg > 0.0 && !o.stereo.right_video_path.empty()) {
    Fail("--fov estimates a mono camera; a stereo sequence (--right-video) needs --calib");
    return kExitUsage;
  }
  std::error_code ec;
  if (!o.add.calibration_path.empty() && !std::filesystem::exists(o.add.calibration_path, ec))
    return Fail("no such calibration file: " + o.add.calibration_path +
                " (without a calibration, give --fov DEG instead of --calib, e.g. --fov 70)");
  const bool created = !std::filesystem::exists(o.project, ec);
  StatusOr<std::unique_ptr<ProjectStore>> store =
      created ? ProjectStore::Create(o.project) : ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if ((*store)->read_only())
    return Fail("cannot add a sequence: " + o.project + " is read-only (" + (*store)->read_only_reason() + ")");
  if (!o.author.empty()) (*store)->set_author(o.author);
  auto discard = [&] {
    if (!created) return;
    store->reset();
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(o.project + suffix, ec);
  };
  if (created || !o.author.empty()) {
    StatusOr<std::optional<std::string>> current = (*store)->GetSetting("author");
    if (current.ok() && !current->has_value()) {
      if (Status s = (*store)->SetSetting("author", (*store)->author()); !s.ok()) {
        discard();
        return Fail(s);
      }
    }
  }
  if (o.stereo.right_video_path.empty() && !o.stereo.calibration_path.empty()) {
    discard();
    Fail("--stereo-calib needs --right-video");
    return kExitUsage;
  }
  // The sequence and its right view in one transaction: a bad right video leaves the project as it was.
  StatusOr<AddSequenceResult> added = Status::Error("not added");
  std::optional<SequenceStereoRecord> stereo;
  Status written = (*store)->RunInTransaction([&]() -> Status {
    added = AddSequenceFromFiles(**store, o.add);
    if (!added.ok()) return added.status();
    if (o.stereo.right_video_path.empty()) return Status::Ok();
    StatusOr<SequenceStereoRecord> attached = AttachStereoFromFiles(**store, added->sequence.id, o.stereo);
    if (!attached.ok()) return attached.status();
    stereo = *attached;
    return Status::Ok();
  });
  if (!written.ok()) {
    discard();
    return Fail(written);
  }
  for (const std::string& w : added->warnings) std::cerr << "twinlabel: warning: " << w << std::endl;
  nlohmann::json doc;
  doc["project"] = o.project;
  doc["created"] = created;
  doc["sequence"] = SequenceToJson(added->sequence);
  doc["sequence"]["intrinsics_estimated"] = !added->calibration_mark.empty();
  doc["sequence"]["intrinsics_source"] = added->calibration_mark.empty() ? "calibration" : added->calibration_mark;
  doc["twin"] = TwinToJson(added->twin);
  doc["twin_reused"] = added->twin_reused;
  if (stereo)
    doc["stereo"] = {{"layout", stereo->layout},
                     {"right_video_path", stereo->right_video_path},
                     {"calibration_path", stereo->calibration_path}};
  doc["warnings"] = added->warnings;
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupNew(CLI::App& command, Runner& run) {
  auto o = std::make_shared<NewOptions>();
  command.add_option("PROJECT", o->project, "project file (*.twinlabel); created when it does not exist")
      ->required();
  command.add_option("--video", o->add.video_path, "video file or image folder")->required();
  command.add_option("--calib", o->add.calibration_path, "camera calibration (OpenCV YAML/XML, ...); or --fov");
  command.add_option("--fov", o->add.fov_deg,
                     "no calibration: estimate a pinhole camera from this horizontal field of view in degrees "
                     "(70 suits a typical 0-degree laparoscope); stored as estimated, replace it with `calib set`")
      ->check(CLI::Range(1.0, 179.0));
  command.add_option("--twin", o->add.twin_path, "patient twin (*.twin.json, mesh folder or mesh file)")->required();
  command.add_flag("--allow-outside-paths", o->add.allow_outside_paths,
                   "the twin.json is your own: let it name structure files by absolute path or outside its folder "
                   "('..'), as `twin init` writes them for meshes elsewhere");
  command.add_option("--patient", o->add.patient_id, "patient identifier");
  command.add_option("--side", o->add.side, "kidney side")->check(CLI::IsMember({"left", "right"}));
  command.add_option("--name", o->add.name, "sequence name (default: the video's file name)");
  command.add_option("--right-video", o->stereo.right_video_path,
                     "stereo: the right view's video (same frame count and size; --video is the left view)");
  command.add_option("--stereo-calib", o->stereo.calibration_path,
                     "stereo calibration (right camera, R, T = right_from_left, mm); default: --calib, which must "
                     "then be stereo");
  command.add_option("--author", o->author, "who is labelling (default: the project's author, else $USER)");
  command.add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunNew(*o); };
}

}  // namespace twinlabel::app
