// twinlabel evaluate PROJECT [--source S] [--sequence S] [--json]: pose and contour errors per sequence.
#include <iostream>
#include <memory>

#include "app/command.h"
#include "labelling/evaluation.h"

namespace twinlabel::app {
namespace {

struct EvaluateArgs {
  std::string project;
  EvaluationOptions options;
  bool json = false;
};

int RunEvaluate(const EvaluateArgs& a) {
  if (!a.options.Check()) {
    std::cerr << "twinlabel evaluate: unknown --source '" << a.options.source
              << "' (tracked, keyframes, or a pose source: fused, tracked_forward, registered_learned, ...)\n";
    return kExitUsage;
  }
  StatusOr<std::unique_ptr<ProjectStore>> store = ProjectStore::Open(a.project, OpenMode::kReadOnly);
  if (!store.ok()) return Fail(store.status());
  StatusOr<std::vector<SequenceEvaluation>> result = EvaluateProject(**store, a.options);
  if (!result.ok()) return Fail(result.status());
  if (a.json) PrintJson(EvaluationToJson(*result, a.options.source));
  else std::cout << EvaluationReport(*result, a.options.source) << std::flush;
  return kExitOk;
}

}  // namespace

void SetupEvaluate(CLI::App& command, Runner& run) {
  auto a = std::make_shared<EvaluateArgs>();
  command.add_option("PROJECT", a->project, "project file (*.twinlabel)")->required();
  command.add_option("--source", a->options.source,
                     "poses judged: tracked (default), keyframes, or a source (fused, registered_learned, ...)");
  command.add_option("--sequence", a->options.sequence, "sequence name or id (default: every sequence)");
  command.add_option("--supersample", a->options.contour.supersample,
                     "render the projected outlines at this multiple of the video resolution")
      ->check(CLI::Range(1, 16));
  command.add_flag("--json", a->json, "print one JSON document on stdout");
  run = [a] { return RunEvaluate(*a); };
}

}  // namespace twinlabel::app
