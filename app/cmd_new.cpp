#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "labelling/project_setup.h"
#include "labelling/record_json.h"

namespace twinlabel::app {
namespace {

struct NewOptions {
  std::string project;
  AddSequenceOptions add;
  std::string author;
  bool json = false;
};

int RunNew(const NewOptions& o) {
  std::error_code ec;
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
  StatusOr<AddSequenceResult> added = AddSequenceFromFiles(**store, o.add);
  if (!added.ok()) {
    discard();
    return Fail(added.status());
  }
  for (const std::string& w : added->warnings) std::cerr << "twinlabel: warning: " << w << std::endl;
  nlohmann::json doc;
  doc["project"] = o.project;
  doc["created"] = created;
  doc["sequence"] = SequenceToJson(added->sequence);
  doc["twin"] = TwinToJson(added->twin);
  doc["twin_reused"] = added->twin_reused;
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
  command.add_option("--calib", o->add.calibration_path, "camera calibration (OpenCV YAML/XML, ...)")->required();
  command.add_option("--twin", o->add.twin_path, "patient twin (*.twin.json, mesh folder or mesh file)")->required();
  command.add_option("--patient", o->add.patient_id, "patient identifier");
  command.add_option("--side", o->add.side, "kidney side")->check(CLI::IsMember({"left", "right"}));
  command.add_option("--name", o->add.name, "sequence name (default: the video's file name)");
  command.add_option("--author", o->author, "who is labelling (default: the project's author, else $USER)");
  command.add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunNew(*o); };
}

}  // namespace twinlabel::app
