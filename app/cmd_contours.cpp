// twinlabel contours add|list|delete: the observed contours of a project's frames (labelling/observed_contour.h).
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "labelling/contour_commands.h"
#include "labelling/pose_exchange.h"
#include "labelling/undo_stack.h"

namespace twinlabel::app {
namespace {

struct ContoursOptions {
  std::string project;
  std::string sequence;
  int64_t frame = -1;
  std::string structure;
  std::string points;       // "x,y;x,y;..."
  std::string points_file;  // JSON [[x, y], ...] or {"points": [...]}
  bool open = false;
  std::string author;
  int64_t id = 0;
  bool json = false;
};

StatusOr<std::vector<Eigen::Vector2d>> ParsePointList(const std::string& text) {
  std::vector<Eigen::Vector2d> out;
  std::stringstream all(text);
  std::string pair;
  while (std::getline(all, pair, ';')) {
    if (pair.find_first_not_of(" \t") == std::string::npos) continue;
    std::stringstream ss(pair);
    double x = 0, y = 0;
    char comma = 0;
    if (!(ss >> x >> comma >> y) || comma != ',' || !(ss >> std::ws).eof())
      return Status::Error("--points: '" + pair + "' is not an x,y pair (write x,y;x,y;...)");
    out.emplace_back(x, y);
  }
  return out;
}

StatusOr<std::vector<Eigen::Vector2d>> ReadPointsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error("cannot read " + path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) return Status::Error(path + " is not JSON");
  StatusOr<std::vector<Eigen::Vector2d>> points = PointsFromJson(j.is_object() && j.contains("points") ? j["points"] : j);
  if (!points.ok()) return points.status().WithContext(path);
  return points;
}

int RunAdd(const ContoursOptions& o) {
  if (o.points.empty() == o.points_file.empty()) {
    std::cerr << "twinlabel contours add: give exactly one of --points and --points-file\n";
    return kExitUsage;
  }
  StatusOr<std::vector<Eigen::Vector2d>> points = o.points.empty() ? ReadPointsFile(o.points_file) : ParsePointList(o.points);
  if (!points.ok()) return Fail(points.status());
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if (!o.author.empty()) (*store)->set_author(o.author);
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(o.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  ObservedContour c;
  c.sequence_id = sequence->id;
  c.frame = o.frame;
  c.structure = o.structure;
  c.points_px = *points;
  c.closed = !o.open;
  UndoStack history(**store);
  auto command = MakeAddContour(c);
  ObservedContourCommand* added = command.get();
  if (Status s = history.Apply(std::move(command)); !s.ok()) return Fail(s);
  const nlohmann::json doc = {{"project", o.project}, {"sequence", sequence->name}, {"id", added->contour_id()},
                              {"frame", c.frame},     {"structure", c.structure},   {"points", c.points_px.size()},
                              {"closed", c.closed}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

int RunList(const ContoursOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  StatusOr<SequenceRecord> sequence = (*store)->FindSequence(o.sequence);
  if (!sequence.ok()) return Fail(sequence.status());
  StatusOr<nlohmann::json> all = ObservedContoursJson(**store, sequence->id);
  if (!all.ok()) return Fail(all.status());
  nlohmann::json list = nlohmann::json::array();
  for (const nlohmann::json& c : *all)
    if (o.frame < 0 || c.at("frame").get<int64_t>() == o.frame) list.push_back(c);
  if (o.json) {
    PrintJson({{"sequence", sequence->name}, {"contours", list}});
    return kExitOk;
  }
  std::cout << list.size() << " observed contour(s) in sequence '" << sequence->name << "'\n";
  for (const nlohmann::json& c : list)
    std::cout << "  id " << c["id"].get<int64_t>() << "  frame " << c["frame"].get<int64_t>() << "  "
              << c["structure"].get<std::string>() << "  " << c["points"].size() << " points"
              << (c["closed"].get<bool>() ? " closed" : " open") << "  by " << c["author"].get<std::string>() << "\n";
  return kExitOk;
}

int RunDelete(const ContoursOptions& o) {
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(o.project, OpenMode::kReadWrite);
  if (!store.ok()) return Fail(store.status());
  if (!o.author.empty()) (*store)->set_author(o.author);
  UndoStack history(**store);
  if (Status s = history.Apply(MakeDeleteContour(o.id)); !s.ok()) return Fail(s);
  const nlohmann::json doc = {{"project", o.project}, {"deleted", o.id}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupContours(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto o = std::make_shared<ContoursOptions>();
  CLI::App* add = command.add_subcommand("add", "Store a contour seen on a frame (audited)");
  add->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  add->add_option("--frame", o->frame, "0-based frame index")->required();
  add->add_option("--structure", o->structure, "name of a structure of the sequence's twin")->required();
  add->add_option("--points", o->points, "raw video pixels: x,y;x,y;...");
  add->add_option("--points-file", o->points_file, "JSON [[x, y], ...] (or {\"points\": [...]}) in raw video pixels");
  add->add_flag("--open", o->open, "an open polyline (default: a closed outline)");
  add->add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  add->add_option("--author", o->author, "who drew it (default: the project's author)");
  add->add_flag("--json", o->json, "print one JSON document on stdout");
  CLI::App* list = command.add_subcommand("list", "List the observed contours of a sequence");
  list->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  list->add_option("--sequence", o->sequence, "sequence name or id (default: the only one)");
  list->add_option("--frame", o->frame, "only this frame");
  list->add_flag("--json", o->json, "print one JSON document on stdout");
  CLI::App* del = command.add_subcommand("delete", "Delete an observed contour by id (audited)");
  del->add_option("PROJECT", o->project, "project file (*.twinlabel)")->required();
  del->add_option("--id", o->id, "contour id (see contours list)")->required();
  del->add_option("--author", o->author, "who deletes it (default: the project's author)");
  del->add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o, add, list] {
    if (add->parsed()) return RunAdd(*o);
    if (list->parsed()) return RunList(*o);
    return RunDelete(*o);
  };
}

}  // namespace twinlabel::app
