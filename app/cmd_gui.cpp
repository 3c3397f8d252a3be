#include "app/command.h"

namespace twinlabel::app {

void SetupGui(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("gui"); };
}

}  // namespace twinlabel::app
