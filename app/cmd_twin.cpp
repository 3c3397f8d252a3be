// `twinlabel twin init`: an editable twin description guessed from meshes, with every doubtful guess listed.
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "assets/twin_guess.h"

namespace twinlabel::app {
namespace {

struct TwinInitOptions {
  std::vector<std::string> inputs;
  std::string out;
  bool force = false;
  bool json = false;
};

int RunTwinInit(const TwinInitOptions& o) {
  std::error_code ec;
  if (std::filesystem::exists(o.out, ec) && !o.force)
    return Fail(o.out + " exists; pass --force to replace it");
  StatusOr<TwinGuess> guess = GuessTwin(o.inputs, o.out);
  if (!guess.ok()) return Fail(guess.status());
  if (Status s = WriteTwinGuess(o.out, *guess); !s.ok()) return Fail(s);
  if (!o.json)
    for (const std::string& w : guess->warnings) std::cerr << "twinlabel: warning: " << w << std::endl;
  nlohmann::json structures = nlohmann::json::array();
  for (const TwinStructure& s : guess->twin.structures)
    structures.push_back({{"name", s.name},
                          {"role", RoleName(s.role)},
                          {"file", s.file},
                          {"vertices", s.mesh.NumVertices()},
                          {"visible", s.visible}});
  const nlohmann::json doc = {{"out", o.out},
                              {"name", guess->twin.name},
                              {"units", guess->description.value("units", "mm")},
                              {"structures", structures},
                              {"outside_paths", guess->outside_paths},
                              {"warnings", guess->warnings}};
  if (o.json) PrintJson(doc); else PrintHuman(doc);
  return kExitOk;
}

}  // namespace

void SetupTwin(CLI::App& command, Runner& run) {
  command.require_subcommand(1);
  auto o = std::make_shared<TwinInitOptions>();
  CLI::App* init = command.add_subcommand(
      "init", "Write an editable *.twin.json guessed from meshes (names, roles, colours) and list the doubtful guesses");
  init->add_option("INPUTS", o->inputs, "one folder of meshes, or mesh files")->required();
  init->add_option("--out", o->out, "the twin description to write (*.twin.json)")->required();
  init->add_flag("--force", o->force, "replace --out when it exists");
  init->add_flag("--json", o->json, "print one JSON document on stdout");
  run = [o] { return RunTwinInit(*o); };
}

}  // namespace twinlabel::app
