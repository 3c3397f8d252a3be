#include "app/command.h"

namespace twinlabel::app {

void SetupRender(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("render"); };
}

}  // namespace twinlabel::app
