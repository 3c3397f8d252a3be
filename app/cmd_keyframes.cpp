#include "app/command.h"

namespace twinlabel::app {

void SetupKeyframes(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("keyframes"); };
}

}  // namespace twinlabel::app
