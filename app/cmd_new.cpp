#include "app/command.h"

namespace twinlabel::app {

void SetupNew(CLI::App& command, Runner& run) {
  command.allow_extras();
  run = [] { return NotImplemented("new"); };
}

}  // namespace twinlabel::app
